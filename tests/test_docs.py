"""The README and docs/ say what the code does: the README stays short (under 6,000
characters, lines under 100), its quickstart is the two make targets, its Python runs, every
link and every named file exists, and the reference in docs/ names only commands, flags, make
targets, scenario keys, summary keys and body-region names the code has. The package's module
docstrings state a contract in at most 25 lines, and no comment or docstring tells history."""

import ast
import dataclasses
import io
import re
import tokenize
from pathlib import Path

import pytest

from hrisafe import cli
from hrisafe.config import ScenarioConfig
from hrisafe.models.body_regions import canonical_name

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
MAX_LINE = 100  # [characters]


def _text(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def _section(text: str, heading: str) -> str:
    """The text under a markdown heading, up to the next heading of the same or a higher level."""
    level = len(heading) - len(heading.lstrip("#"))
    lines = text.splitlines()
    start = lines.index(heading) + 1
    end = next(
        (i for i in range(start, len(lines)) if re.match(rf"#{{1,{level}}} ", lines[i])),
        len(lines),
    )
    return "\n".join(lines[start:end])


def _code_blocks(text: str) -> list[str]:
    return re.findall(r"^```[a-z]*\n(.*?)^```", text, flags=re.M | re.S)


def test_readme_is_short():
    assert len(_text(README)) < 6000


@pytest.mark.parametrize("path", [README, *DOCS], ids=lambda p: p.name)
def test_lines_are_short(path):
    sizes = [(n, len(line)) for n, line in enumerate(_text(path).splitlines(), 1)]
    assert [(n, size) for n, size in sizes if size > MAX_LINE] == []


def test_quickstart_is_the_two_make_targets():
    blocks = _code_blocks(_section(_text(README), "## Quickstart"))
    assert blocks[0].split("\n")[:-1] == ["make demo", "make test"]
    assert len(blocks) == 1


def test_make_targets_named_exist():
    targets = set(re.findall(r"^([a-z][\w-]*):", _text(ROOT / "Makefile"), flags=re.M))
    named = set()
    for path in [README, *DOCS]:
        named |= set(re.findall(r"`make ([a-z][\w-]*)", _text(path)))
    assert named and named <= targets, named - targets


@pytest.mark.parametrize("path", [README, *DOCS], ids=lambda p: p.name)
def test_links_and_named_files_exist(path):
    text = _text(path)
    links = [t for t in re.findall(r"\]\(([^)#]+)", text) if "://" not in t]
    missing = [t for t in links if not (path.parent / t).exists()]
    # A project path named in the text (not one of another project's, such as drake/examples/).
    named = re.findall(r"(?<![\w/.-])((?:hrisafe|tests|benchmarks|examples|docs)/[\w/.-]*\w)", text)
    missing += [p for p in named if "*" not in p and not (ROOT / p).exists()]
    assert missing == []


def test_readme_python_runs():
    (snippet,) = re.findall(r"^```python\n(.*?)^```", _text(README), flags=re.M | re.S)
    assert len(snippet.splitlines()) == 5
    namespace: dict = {}
    exec(compile(snippet, "README.md", "exec"), namespace)  # noqa: S102
    assert namespace["run"].summary["peak_body_force_N"] > 0.0


def _documented_commands() -> dict[str, str]:
    text = _text(ROOT / "docs" / "commands.md")
    names = re.findall(r"^## hrisafe (\w+)$", text, flags=re.M)
    return {name: _section(text, f"## hrisafe {name}") for name in names}


def test_command_reference_lists_every_command():
    assert list(_documented_commands()) == list(cli.COMMANDS)


def test_documented_flags_exist():
    for name, section in _documented_commands().items():
        parser = cli._build_parser([name]).command_parser
        flags = {s for action in parser._actions for s in action.option_strings}
        others = "|".join(c for c in cli.COMMANDS if c != name)
        own = re.sub(rf"`(?:hrisafe )?(?:{others}) [^`]*`", "", section)  # another's flags
        named = set(re.findall(r"(?<![\w-])--[a-z][\w-]*", own))
        assert named <= flags, (name, named - flags)


def _fields(cls) -> dict:
    return {f.name: f for f in dataclasses.fields(cls)}


def test_documented_scenario_keys_exist():
    text = _section(_text(ROOT / "docs" / "configuration.md"), "## Keys")
    rows = re.findall(r"^\| (\S+) \| (.*?) \|", text, flags=re.M)[2:]  # past header and rule
    top = _fields(ScenarioConfig)
    assert len(rows) > 10
    for section, keys in rows:
        names = re.findall(r"`(\w+)`", keys)
        if section == "(top)":
            assert set(names) <= set(top)
            continue
        section = section.strip("`")
        cls = top[section].default_factory().__class__
        assert set(names) <= set(_fields(cls)), (section, set(names) - set(_fields(cls)))


def test_documented_summary_keys_are_written():
    text = _section(_text(ROOT / "docs" / "outputs.md"), "## summary.json")
    source = "\n".join(_text(p) for p in (ROOT / "hrisafe").rglob("*.py"))
    keys = set(re.findall(r"`([a-z][a-z0-9]*_\w+)`", text))  # snake_case names, no dotted keys
    assert len(keys) > 10
    assert {k for k in keys if f'"{k}"' not in source} == set()


def test_vocabulary_table_matches_the_tables():
    text = _section(_text(ROOT / "docs" / "models.md"), "## One vocabulary")
    rows = re.findall(r"^\| `(\w+)`( \((?:thesis|ISO/TS 15066)\))? \| (.*?) \|", text, flags=re.M)
    assert len(rows) >= 8
    for canonical, which, aliases in rows:
        tables = {" (thesis)": ["thesis_table_1"], " (ISO/TS 15066)": ["iso_ts_15066"]}.get(
            which, ["iso_ts_15066", "thesis_table_1"]
        )
        for alias in re.findall(r"`(\w+)`", aliases):
            hits = [t for t in tables if _resolves(alias, t, canonical)]
            assert hits, (alias, canonical)


def _resolves(name: str, table: str, canonical: str) -> bool:
    try:
        return canonical_name(name, table) == canonical
    except ValueError:
        return False


MODULES = sorted((ROOT / "hrisafe").rglob("*.py"))
MAX_MODULE_DOCSTRING = 25  # [lines]; derivations go to docs/derivations.md


def test_module_docstrings_are_short():
    sizes = {}
    for path in MODULES:
        doc = ast.get_docstring(ast.parse(_text(path)), clean=False)
        sizes[str(path.relative_to(ROOT))] = len(doc.splitlines()) if doc else 0
    assert {p: n for p, n in sizes.items() if n > MAX_MODULE_DOCSTRING} == {}


#: Phrases that narrate the code's past instead of stating what it is.
HISTORY = re.compile(
    r"\bissue \d+|\bthe issue's\b|before the split|always offered|\bas before\b|\bno longer\b"
    r"|\bused to be\b|\bpreviously\b|\bformerly\b|re-exported",
    flags=re.I,
)


def _comments_and_docstrings(path: Path) -> list[tuple[int, str]]:
    text = _text(path)
    found = [
        (tok.start[0], tok.string)
        for tok in tokenize.generate_tokens(io.StringIO(text).readline)
        if tok.type == tokenize.COMMENT
    ]
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                found.append((node.body[0].lineno, doc))
    return found


def test_no_history_in_comments_or_docstrings():
    told = [
        f"{path.relative_to(ROOT)}:{line}: {HISTORY.search(text).group(0)}"
        for path in MODULES
        for line, text in _comments_and_docstrings(path)
        if HISTORY.search(text)
    ]
    told += [
        f"{path.relative_to(ROOT)}:{n}: {HISTORY.search(line).group(0)}"
        for path in [README, *DOCS]
        for n, line in enumerate(_text(path).splitlines(), 1)
        if HISTORY.search(line)
    ]
    assert told == []
