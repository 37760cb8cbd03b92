"""Where the tests find the real recordings: ``$BNPTREE_SHARED/data`` (the examples and
``bnptree bench`` read the same variable), by default ``../shared/data`` beside the
repository (docs/data.md)."""

import os

SHARED = os.environ.get("BNPTREE_SHARED",
                        os.path.join(os.path.dirname(__file__), "..", "..", "shared"))


def data_file(*parts: str) -> str:
    """The path of a shared data file; a FileNotFoundError that says where it was looked
    for (and how to point elsewhere) when it is not there."""
    path = os.path.join(SHARED, "data", *parts)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{os.path.abspath(path)} not found: the tests read the real "
                                "recordings from ../shared/data beside the repository, or "
                                "from $BNPTREE_SHARED/data")
    return path
