"""The scene description: nodes and items (`description`), and the expressions and tracks they hold,
with their walks and their Charli text (`expr`)."""
