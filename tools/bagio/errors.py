"""Exit codes shared with the C++ CLI (docs/conventions.md): 2 input error, 1 runtime failure."""


class BagInputError(Exception):
    """Bad input (bag, mapping file, session, options): exit 2. The message names the file."""


class BagRuntimeError(Exception):
    """A step failed although the input looked valid (e.g. a write failed): exit 1."""
