"""The docs name only files the repo holds, and every example config still loads (issue 20).

Each number in README.md and docs/*.md names the command that made it; a command whose input file is not in
the repo cannot be rerun. The doc test walks the docs' code (inline spans, fenced and indented blocks) and
fails, naming doc and line, on a *.toml or *.py path that is neither a repo file nor a placeholder listed in
PLACEHOLDERS nor written by an earlier line of the same code block. The example test loads every
examples/**/*.toml through the config loader of the command its header runs it with, so a renamed key
cannot leave an example behind. Nothing is simulated.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hvisph.config import DirectConfig, SPCConfig, WhippleConfig
from hvisph.studies.study_config import load_equivalence_study

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
EXAMPLES = sorted((ROOT / "examples").rglob("*.toml"))

#: names in the docs that stand for the reader's own file, not a file of the repo: name -> why
PLACEHOLDERS = {
    "STUDY.toml": "the reader's equivalence study file (the argument's metavar in `hvisph equivalence --help`)",
    "FILE.toml": "any run config of the reader's (the README's `--config FILE.toml`)",
    "my_spc.toml": "the reader's SPC config in docs/studies.md's laptop block, said so above the block",
    "config.toml": "the config a run writes into its run folder (docs/studies.md), an output",
}

#: the config loader of each command that takes an example file, as that command's CLI loads it
LOADERS = {
    "spc": SPCConfig.from_toml,
    **dict.fromkeys(["ensemble", "convergence", "calibrate", "sizing"], SPCConfig.from_toml),  # --config
    **dict.fromkeys(["whipple", "ballistic-limit"], WhippleConfig.from_toml),
    "direct": DirectConfig.from_toml,
    "equivalence": load_equivalence_study,
}

_PATH = re.compile(r"(?<![\w./-])((?:[\w.-]+/)*[\w.-]*\w\.(?:toml|py))(?![\w/])")
_SCRIPT = re.compile(r"\bpython3?\s+([\w.-]+\.py)\b")
_WRITTEN = re.compile(r">\s*([\w./-]+)")
_SPAN = re.compile(r"`([^`]+)`")


def code_in(text: str):
    """(line number, code, block) of each piece of code in Markdown ``text``: every line of a fenced or
    indented code block (``block``: the line its block starts on) and every inline code span (``block``
    None; a span may run over a line break and counts from the line it starts on)."""
    prose, block, fenced = [], None, False
    for number, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            block = number if fenced else None
            prose.append("")
        elif fenced or line.startswith("    "):
            block = block or number
            prose.append("")
            yield number, line, block
        else:
            block = None
            prose.append(line)
    joined = "\n".join(prose)
    for span in _SPAN.finditer(joined):
        yield joined.count("\n", 0, span.start()) + 1, span.group(1), None


def paths_in(code: str) -> list[str]:
    """The files a piece of code names: every *.toml, every *.py with a directory, and the script of
    ``python NAME.py`` (a bare NAME.py elsewhere is a module's name, as in the README's layout list)."""
    named = [p for p in _PATH.findall(code) if p.endswith(".toml") or "/" in p]
    return named + _SCRIPT.findall(code)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_doc_code_names_files_in_the_repo(doc):
    """Every file named in a doc's code is in the repo, a placeholder, or written by an earlier line of the
    same block (``hvisph equivalence --template > study.toml`` then ``hvisph equivalence study.toml``)."""
    missing, written = [], {}
    for number, code, block in code_in(doc.read_text(encoding="utf-8")):
        made = written.setdefault(block, set()) if block else set()
        made.update(_WRITTEN.findall(code))
        missing += [f"{doc.relative_to(ROOT)}:{number}: {path}" for path in paths_in(code)
                    if path not in made and path not in PLACEHOLDERS and not (ROOT / path).is_file()]
    assert not missing, "files named in the docs that the repo does not hold:\n" + "\n".join(missing)


def test_every_placeholder_is_used():
    """An allowed placeholder that no doc names any more is taken off the list, so the list stays the docs'."""
    text = "".join(doc.read_text(encoding="utf-8") for doc in DOCS)
    assert [name for name in PLACEHOLDERS if name not in text] == []


def test_docs_point_inside_the_repo():
    """No doc sends the reader to /tmp: a file there is gone after the session that made it."""
    hits = [f"{doc.relative_to(ROOT)}:{number}" for doc in DOCS
            for number, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), 1)
            if re.search(r"(?<![\w.])/tmp\b", line)]
    assert hits == []


def header_command(path: Path) -> str | None:
    """The hvisph command that the example's header comment runs it with: the first ``hvisph NAME`` on a
    comment line that names the file by its repo path."""
    name = path.relative_to(ROOT).as_posix()
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            return None
        if name in line and (command := re.search(r"\bhvisph\s+([\w-]+)", line)):
            return command.group(1)
    return None


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.relative_to(ROOT / "examples").as_posix())
def test_example_config_loads_for_its_command(path):
    """Each example is accepted by the loader of the command its header shows (``hvisph spc --config
    examples/...``): the same validation that command applies before any run."""
    command = header_command(path)
    assert command in LOADERS, (f"{path.relative_to(ROOT)}: its header comment must show the hvisph command "
                                f"that reads it, one of {sorted(LOADERS)}")
    LOADERS[command](path)


def test_code_cites_only_sections_docs_physics_has():
    """A "docs/physics.md section N.M" (or "sections N-M", "physics.md §N") citation in the code, the
    tests, bench/ or examples/ (*.py, *.toml) names a heading number of docs/physics.md (``## 3. ...``,
    ``### 3.2 ...``), and none cites a numbered test of physics.md, which has none: a section of a reference
    kept outside the repo cannot be looked up. Failures name file:line and the missing number."""
    heading = re.compile(r"^#{2,}\s+(\d+(?:\.\d+)*)\.?\s", re.MULTILINE)
    have = set(heading.findall((ROOT / "docs" / "physics.md").read_text(encoding="utf-8")))
    assert {"1", "7"} <= have, "no numbered headings parsed from docs/physics.md"
    number = r"\d+(?:\.\d+)?"
    cite = re.compile(rf"physics\.md(?:'s)?[\s#(,]*(?:sections?\s*|§\s*)?"
                      rf"({number}(?:\s*(?:-|,|and)\s*{number})*)")
    test_number = re.compile(r"physics\.md\b[^\n]{0,40}?\btests?\s+\d+")
    bad = []
    for path in sorted(p for folder in ("src", "tests", "bench", "examples") for ext in ("py", "toml")
                       for p in (ROOT / folder).rglob(f"*.{ext}")):
        text = path.read_text(encoding="utf-8")
        if "physics.md" not in text:
            continue
        def where(m, path=path, text=text):
            return f"{path.relative_to(ROOT)}:{text.count(chr(10), 0, m.start()) + 1}"
        for m in cite.finditer(text):
            bad += [f"{where(m)}: section {n}" for n in re.findall(number, m.group(1)) if n not in have]
        bad += [f"{where(m)}: {m.group(0)!r} (physics.md has no numbered tests)"
                for m in test_number.finditer(text)]
    assert not bad, "citations of docs/physics.md sections it does not have:\n" + "\n".join(bad)
