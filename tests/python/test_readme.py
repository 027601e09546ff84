"""The five lines of README.md (and docs/python.md) print what the documents say they print."""
import contextlib
import io
import re

import pytest


def blocks(text):
    """The first ```python block that imports activeaero, and the ``` block after it (its output)."""
    match = re.search(r"```python\n(import activeaero\n.*?)```\s*\n(?:[^`]*?)```\n(.*?)```", text, re.S)
    assert match, "no five-line block followed by its output"
    return match.group(1), match.group(2)


@pytest.mark.parametrize("document", ["README.md", "docs/python.md"])
def test_five_lines_print_the_documented_output(source_dir, document):
    with open(f"{source_dir}/{document}", encoding="utf-8") as f:
        code, expected = blocks(f.read())
    assert len(code.strip().splitlines()) == 5
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, document, "exec"), {})
    assert out.getvalue() == expected
