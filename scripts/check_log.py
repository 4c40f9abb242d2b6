#!/usr/bin/env python3
"""Check alight flight logs from outside: read them with the Python `mcap` reader (PyPI) and
validate every JSON channel's schema (JSON Schema draft 2020-12) and every message against it.

    python3 scripts/check_log.py FILE.mcap [FILE.mcap ...]

Needs `pip install mcap jsonschema` (.ci/run installs them into a virtual environment).
Exits 0 when every file reads and validates, 1 otherwise, naming the first problem of each file.
"""

import json
import sys

from jsonschema import Draft202012Validator
from mcap.reader import make_reader

REQUIRED_METADATA = ["format", "log_format_version", "alight_version", "commit", "seed",
                     "task", "camera", "scenario", "stack"]
REQUIRED_TOPICS = ["/alight/input", "/alight/output", "/world/truth", "/tf", "/scene", "/log"]
# A flight through MAVLink (`alight fly --log`) has no world, and the autopilot's clock.
REQUIRED_TOPICS_MAVLINK = ["/alight/input", "/alight/output", "/mavlink/clock"]


def check(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None:
            return "no summary section (the file was not closed)"
        metadata = {}
        for record in reader.iter_metadata():
            if record.name == "alight":
                metadata = dict(record.metadata)
        missing = [k for k in REQUIRED_METADATA if k not in metadata]
        if missing:
            return f"metadata record lacks {missing}"
        validators = {}
        for schema_id, schema in summary.schemas.items():
            if schema.encoding != "jsonschema":
                return f"schema {schema.name}: encoding {schema.encoding!r}, expected jsonschema"
            doc = json.loads(schema.data)
            Draft202012Validator.check_schema(doc)
            validators[schema_id] = Draft202012Validator(doc)
        topics = {c.topic for c in summary.channels.values()}
        field = metadata.get("source") == "mavlink"
        required = REQUIRED_TOPICS_MAVLINK if field else REQUIRED_TOPICS
        absent = [t for t in required if t not in topics]
        if absent:
            return f"channels missing: {absent}"
        counts = {}
        last_time = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding != "json":
                return f"{channel.topic}: message encoding {channel.message_encoding!r}"
            doc = json.loads(message.data)
            errors = sorted(validators[schema.id].iter_errors(doc), key=lambda e: e.path)
            if errors:
                e = errors[0]
                return f"{channel.topic} message {counts.get(channel.topic, 0)}: {e.message} at {list(e.path)}"
            if message.log_time < last_time.get(channel.topic, 0):
                return f"{channel.topic}: log times go backwards at message {counts[channel.topic]}"
            last_time[channel.topic] = message.log_time
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
        stats = summary.statistics
        if stats is not None and stats.message_count != sum(counts.values()):
            return f"statistics say {stats.message_count} messages, read {sum(counts.values())}"
        inputs, outputs = counts.get("/alight/input", 0), counts.get("/alight/output", 0)
        # A MAVLink flight has an output only where the pilot ran (while commanding).
        if inputs == 0 or (inputs != outputs if not field else not 0 < outputs <= inputs):
            return f"{inputs} inputs and {outputs} outputs"
        print(f"{path}: {sum(counts.values())} messages on {len(counts)} channels valid "
              f"({len(validators)} schemas)")
        return None


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    failed = False
    for path in sys.argv[1:]:
        try:
            problem = check(path)
        except Exception as e:  # a reader or schema error: report it as the file's problem
            problem = f"{type(e).__name__}: {e}"
        if problem:
            print(f"{path}: {problem}", file=sys.stderr)
            failed = True
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
