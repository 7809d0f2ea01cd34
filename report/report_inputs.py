"""What the report scripts read and how they refuse bad input: one InputError (exit 2, the
message starts with the file) and one JSON reader for make_index.py and make_calreport.py."""
import json


class InputError(Exception):
    """Bad input (exit 2); the message starts with the file."""


def read_json(path, what="JSON"):
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read {what} ({e.strerror})") from e
    except ValueError as e:
        raise InputError(f"{path}: {what} is not valid JSON ({e})") from e
