"""The test suite's own rules: test modules never import one another (shared helpers live in
tests/helpers.py, tests/strategies.py or a conftest), and none edits sys.path (pyproject's
`pythonpath = ["tests"]` puts the helpers within reach)."""

import ast
from pathlib import Path

from slow import SLOW_MODULES, SLOW_TESTS

TESTS = Path(__file__).resolve().parent
MODULES = sorted(TESTS.rglob("*.py"))


def imported(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_no_test_module_imports_another():
    offenders = [f"{p.relative_to(TESTS)} imports {name}" for p in MODULES for name in imported(p)
                 if name.split(".")[-1].startswith("test_")]
    assert offenders == []


def test_no_test_module_edits_sys_path():
    offenders = [str(p.relative_to(TESTS)) for p in MODULES if p.name != "test_hygiene.py"
                 and "sys.path.insert" in p.read_text()]
    assert offenders == []


def test_the_slow_table_names_modules_and_tests_that_exist():
    for module in SLOW_MODULES:
        assert (TESTS / module).exists(), module
    for test in SLOW_TESTS:
        module, name = test.split("::")
        assert f"def {name}(" in (TESTS / module).read_text(), test
