"""`charli.__all__` is the package's public surface: complete, every name resolving, each documented."""

import inspect

import charli

# public by protocol, not API: IPython calls it for `%load_ext charli`
NOT_API = {"load_ipython_extension"}


def public_names() -> set[str]:
    return {n for n in dir(charli) if not n.startswith("_") and n not in NOT_API
            and not inspect.ismodule(getattr(charli, n)) and n not in {"annotations", "TYPE_CHECKING"}}


def test_all_names_every_public_attribute_and_nothing_else():
    assert len(charli.__all__) == len(set(charli.__all__))
    assert set(charli.__all__) == public_names()


def test_every_exported_name_has_its_own_docstring():
    for name in charli.__all__:
        value = getattr(charli, name)
        doc = value.__dict__.get("__doc__") if isinstance(value, type) else value.__doc__
        assert doc and doc.strip(), f"charli.{name} has no docstring of its own"
