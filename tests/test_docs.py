"""The Python examples in the docs run as written (each page's blocks in order, in one
namespace)."""

import os
import re

import pytest

DOCS = os.path.join(os.path.dirname(__file__), "..", "docs")
PAGES = ["models.md", "moves.md"]


def _blocks(page):
    with open(os.path.join(DOCS, page)) as fh:
        return re.findall(r"```python\n(.*?)```", fh.read(), flags=re.S)


@pytest.mark.parametrize("page", PAGES)
def test_python_blocks_run(page):
    blocks = _blocks(page)
    assert blocks, page
    namespace = {}
    for block in blocks:
        exec(compile(block, page, "exec"), namespace)  # noqa: S102
