"""The Python examples of the documentation run as written and print what they show.

Every ```python block of README.md, docs/python.md and docs/studies.md is run, each on its own (a fresh
namespace: a reader can paste any one of them), from a scratch directory that links the
repository's docs/, tests/, examples/ and tools/, so that the blocks' relative paths
(docs/examples/two-modes.json) resolve as they do from the repository's top while the files
they write (frames.csv, a figure) stay out of the source tree.

- A block whose first line starts with ``>>>`` is a doctest: each output shown is compared
  with what the statement prints (doctest.ELLIPSIS and NORMALIZE_WHITESPACE; a traceback's
  "Traceback (most recent call last):" and "..." lines stand for the stack).
- Any other block is a script; a line ending in ``# -> TEXT`` says that the script prints
  TEXT there: the lines it prints must be those TEXTs, in order (a script without them
  only has to run).
- ``<!-- python: not-run: REASON -->`` on the line before a block skips it; a block that
  draws (matplotlib) or uses to_pandas() is skipped where that module is missing. A block
  skipped as ``not-run: cluster: ...`` starts a dask cluster: test_study_cluster.py runs it,
  inside a private network namespace.

ctest runs this as part of Python.Module (tests/CMakeLists.txt: pytest on tests/python).
"""
import contextlib
import doctest
import io
import os
import pathlib
import re

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")  # a figure in a block is drawn off-screen

SOURCE = pathlib.Path(os.environ.get("HYBRIDSIM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
DOCUMENTS = ("README.md", "docs/python.md", "docs/studies.md")
LINKED = ("docs", "tests", "examples", "tools")
SKIP = re.compile(r"^<!-- python: not-run: (.+) -->$")
SHOWN = re.compile(r"#\s*->\s?(.*)$")


def python_blocks(document):
    """(first line number, text, skip reason or None) of each ```python block."""
    lines = (SOURCE / document).read_text(encoding="utf-8").splitlines()
    blocks, k = [], 0
    while k < len(lines):
        if lines[k].strip() != "```python":
            k += 1
            continue
        m = SKIP.match(lines[k - 1].strip()) if k else None
        start, k = k + 1, k + 1
        while k < len(lines) and lines[k].strip() != "```":
            k += 1
        if k == len(lines):
            raise AssertionError(f"{document}:{start}: a ```python block that does not end")
        blocks.append((start + 1, "\n".join(lines[start:k]) + "\n", m.group(1) if m else None))
        k += 1
    return blocks


CASES = [(doc, line, text, skip) for doc in DOCUMENTS for (line, text, skip) in python_blocks(doc)]


def test_the_documents_have_python_examples():
    # A parser that found nothing would pass every document.
    found = {doc: sum(1 for c in CASES if c[0] == doc) for doc in DOCUMENTS}
    assert found["README.md"] >= 1, found
    assert found["docs/python.md"] >= 8, found


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    for d in LINKED:
        (tmp_path / d).symlink_to(SOURCE / d, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def needs(text):
    """The optional modules a block uses (pytest skips it without them)."""
    out = []
    if "matplotlib" in text or "--plot" in text:
        out.append("matplotlib")
    if "to_pandas" in text:
        out.append("pandas")
    return out


def run_doctest(where, text, lineno):
    parser = doctest.DocTestParser()
    test = parser.get_doctest(text, {"__name__": "__doc_example__"}, where, where.split(":")[0], lineno - 1)
    assert test.examples, f"{where}: no >>> examples in a block that starts with >>>"
    report = io.StringIO()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    result = runner.run(test, out=report.write, clear_globs=True)
    if result.failed:
        pytest.fail(f"{where}: {result.failed} of {result.attempted} examples differ from the document:\n"
                    f"{report.getvalue()}", pytrace=False)


def run_script(where, text):
    shown = [m.group(1).rstrip() for m in (SHOWN.search(ln) for ln in text.splitlines()) if m]
    out = io.StringIO()
    code = compile(text, where, "exec")
    with contextlib.redirect_stdout(out):
        exec(code, {"__name__": "__main__"})
    if shown:
        printed = [ln.rstrip() for ln in out.getvalue().splitlines()]
        assert printed == shown, f"{where}: the script printed\n{out.getvalue()}\nthe document shows\n" + \
            "\n".join(shown)


@pytest.mark.parametrize("doc,line,text,skip", CASES, ids=[f"{c[0]}:{c[1]}" for c in CASES])
def test_example_runs_as_documented(doc, line, text, skip, scratch):
    if skip:
        pytest.skip(f"{doc}:{line}: {skip}")
    where = f"{doc}:{line}"
    for module in needs(text):
        pytest.importorskip(module, reason=f"{where} needs {module}")
    first = next((ln for ln in text.splitlines() if ln.strip()), "")
    if first.lstrip().startswith(">>>"):
        run_doctest(where, text, line)
    else:
        run_script(where, text)


def test_a_wrong_output_fails(scratch):
    # The checks themselves: a shown value that the code does not print is a failure.
    with pytest.raises(pytest.fail.Exception, match="differ from the document"):
        run_doctest("wrong.md:1", ">>> print(1 + 1)\n3\n", 1)
    with pytest.raises(AssertionError, match="the script printed"):
        run_script("wrong.md:1", "print(1 + 1)  # -> 3\n")
    run_doctest("right.md:1", ">>> print(1 + 1)\n2\n", 1)
    run_script("right.md:1", "print(1 + 1)  # -> 2\n")
