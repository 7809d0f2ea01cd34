#!/usr/bin/python3
"""Validate JSON files against the suite's JSON Schemas (docs/schemas/*.schema.json).

usage: validate_json.py SCHEMA FILE [FILE ...]
Exit codes: 0 all valid, 3 a file does not match its schema (each error printed with its path in
the document), 2 a file or the schema is missing or not JSON.
Runs under Debian's /usr/bin/python3 with python3-jsonschema (draft 2020-12).
"""
import json
import sys

try:
    import jsonschema
except ImportError:
    sys.stderr.write("validate_json: python3-jsonschema is missing (run tools/setup.sh)\n")
    sys.exit(2)


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        sys.stderr.write(f"validate_json: {path}: cannot read: {e.strerror}\n")
    except json.JSONDecodeError as e:
        sys.stderr.write(f"validate_json: {path}: not JSON: {e}\n")
    sys.exit(2)


def main(argv):
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    schema = load(argv[1])
    validator = jsonschema.Draft202012Validator(schema)
    bad = 0
    for path in argv[2:]:
        errors = sorted(validator.iter_errors(load(path)), key=lambda e: list(e.absolute_path))
        for e in errors:
            where = "/".join(str(p) for p in e.absolute_path) or "(top)"
            sys.stderr.write(f"validate_json: {path}: at {where}: {e.message}\n")
        bad += bool(errors)
    return 3 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
