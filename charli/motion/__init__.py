"""Motion: interpolation functions, the event list, the high-level controllers (physics/ holds their
maths) and bake; the tracks themselves are expressions (`charli.scene.expr`)."""
