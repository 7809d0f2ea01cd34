"""What the report scripts read and how they refuse bad input: one InputError (exit 2, the
message starts with the file) and one JSON and one YAML reader for make_index.py and
make_calreport.py."""
import json

import yaml


class InputError(Exception):
    """Bad input (exit 2); the message starts with the file."""


def _read(path, what, load, kind, syntax_errors):
    try:
        with open(path) as f:
            return load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read {what} ({e.strerror})") from e
    except syntax_errors as e:
        raise InputError(f"{path}: {what} is not valid {kind} ({e})") from e


def read_json(path, what="JSON"):
    return _read(path, what, json.load, "JSON", ValueError)


def read_yaml(path, what="YAML"):
    return _read(path, what, yaml.safe_load, "YAML", yaml.YAMLError)
