"""The table of slow tests, read by conftest.py to mark them `slow`."""

# The tests over ~2 s (measured with --durations): whole modules, and single tests by name. Kept in
# one table rather than a marker in each module, so that `pytest -m "not slow"` (the quick loop,
# under a minute) and `make test` (everything) are decided in one place.
SLOW_MODULES = {
    "fuzz/test_fuzz.py",                   # the fuzzer's slice: 2,000 cases in child processes
    "render/test_farm.py",                 # a Dask cluster of worker processes
    "render/test_render_pov.py",           # POV-Ray
    "render/test_render_video.py",         # video encoding
    "export/test_real_tools.py",           # POV-Ray and the USD / glTF tools on the exports
    "studio/test_browser.py",              # Chromium
    "studio/test_browser_edits.py",
    "studio/test_frontend.py",             # npm: the page's unit tests and a build
    "notebook/test_jupyterlab.py",         # JupyterLab in Chromium
    "notebook/test_notebook.py",           # IPython kernels
    "lsp/test_lsp_server.py",              # the language server over stdio
}
SLOW_TESTS = {
    "reference/test_docs.py::test_site_builds_strictly",            # mkdocs build
    "export/test_export_pov.py::test_povray_renders_the_export",    # POV-Ray
    "export/test_export_pov.py::test_povray_shows_the_colour_where_the_camera_sees_it",
    "render/test_render_cli.py::test_render_mp4_of_the_whole_animation",   # video
    "render/test_render_cli.py::test_png_sequence_and_gif_and_poster",
    # over 10 s each in a full run on a loaded machine (about 2 s idle), --durations=100
    "export/test_export_gltf.py::test_animated_colour_as_a_material_switch_in_linear_light",
    "export/test_export_gltf.py::test_conformance_examples_match_the_kernel",
    "export/test_export_gltf.py::test_animated_lines_grow_linearly_with_the_frames",
    "export/test_export_obj.py::test_reloads_with_trimesh_with_the_kernel_s_vertices",
    "export/test_export_rib.py::test_conformance_examples",
    "kernel/test_long_expressions.py::test_a_long_sum_in_every_position_realises_and_round_trips",
    "kernel/test_long_expressions.py::test_a_long_chain_is_an_argument",
    "kernel/test_long_expressions.py::test_long_chains_of_every_operator_in_the_command_line",
    "kernel/test_text_edits.py::test_a_text_edit_equals_a_fresh_load",
    "kernel/test_incremental.py::test_incremental_updates_equal_a_fresh_traversal",
    "kernel/test_undo.py::test_undo_all_gives_the_original_and_redo_all_the_edited",
    "lang/test_lexer.py::test_a_plain_statement_parses_as_its_tokens_do",
    "types/test_polygonise.py::test_updating_box_by_box_gives_the_mesh_built_from_nothing",
    "types/test_shipped_types.py::test_torus",
    "render/test_framing.py::test_every_frame_of_a_moving_example_keeps_its_pixels_inside_the_picture",
    "editors/test_grammar.py::test_package_script_builds_the_vsix",
    "test_cli_hostile.py::test_each_case_is_a_positioned_error_of_check_and_realise",
    "test_cli_hostile.py::test_a_100000_term_sum_just_works",
}
