"""MkDocs hook: the language reference's pages, made from the registries as the site is built.

In: the site's files. Out: the same with `reference/*.md` added (charli.reference.markdown), so
the reference shows exactly the types an installed Charli knows, plug-ins included.
"""

from mkdocs.structure.files import File


def on_files(files, config):
    from charli.reference import entries
    from charli.reference.markdown import pages

    for path, text in pages(entries()).items():
        files.append(File.generated(config, path, content=text))
    return files
