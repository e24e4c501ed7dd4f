"""Charli source ⇄ scene description: the lexer, parser and syntax tree, `include`, the resolver, the
writer, and the edits (Charli text in, reversible changes of the description out)."""
