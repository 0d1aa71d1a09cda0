#!/usr/bin/env python3
"""Independent check of a coload MCAP recording with the reference Python reader.

Usage: .pytools/bin/python scripts/check_mcap.py FILE [--expect-topic T ...]
       (scripts/install_pytools.sh creates .pytools/ with the pinned mcap and jsonschema)

Reads FILE with Python's `mcap` (not our Rust code), prints one JSON object on stdout:

    {"file": ..., "has_summary": bool, "message_count": n,
     "time_range_ns": [first, last] | null,
     "channels": [{"id", "topic", "schema", "schema_encoding", "message_encoding",
                   "messages"}, ...],
     "metadata": [names], "problems": [strings]}

and exits 1 if there is any problem:
- the file has no summary, or the summary's statistics disagree with the messages read;
- a linear read in file order (chunk CRCs checked) and the indexed read disagree;
- a log_time is earlier than the previous message's (file order is time order);
- a JSON message is not valid JSON (NaN/Infinity included), its channel's schema is not
  a valid JSON Schema, or the message does not validate against it;
- a JSON channel's schema would be refused by Foxglove's JSON Schema parser (which drops
  the whole topic at load): `foxglove_schema_problems` walks it as
  lichtblick-suite/lichtblick packages/mcap-support/src/parseJsonSchema.ts does;
- a chunk holds no messages, or a chunk's (or its chunk index's) message_start_time /
  message_end_time differ from the smallest / largest log_time of its messages;
- an --expect-topic has no channel or no messages.
Exit 2 when the file cannot be read at all.
"""

import argparse
import json
import sys

try:
    import jsonschema
    from mcap.reader import NonSeekingReader, make_reader
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk
except ImportError as e:  # pragma: no cover - environment problem
    print(f"check_mcap: {e}; run scripts/install_pytools.sh and use .pytools/bin/python",
          file=sys.stderr)
    sys.exit(2)

MAX_PROBLEMS_PER_CHANNEL = 5


def reject_constant(name):
    raise ValueError(f"non-finite number {name} (JSON has no NaN/Infinity)")


def foxglove_schema_problems(schema):
    """What Foxglove's parseJsonSchema would refuse (empty: accepted), walked as that parser
    does (lichtblick-suite/lichtblick packages/mcap-support/src/parseJsonSchema.ts, commit
    66adecb; the same rules as src/record/schema_check.rs, written independently here)."""
    out = []

    def walk_object(node, path):
        if not isinstance(node, dict) or node.get("type") != "object":
            got = node.get("type") if isinstance(node, dict) else node
            out.append(f"{path or '(root)'}: needs \"type\": \"object\", got {got!r}")
            return
        props = node.get("properties")
        if props is None:
            props = {}
        if not isinstance(props, dict):
            out.append(f"{path or '(root)'}: properties must be an object")
            return
        for name, field in props.items():
            walk_field(field, f"{path}.{name}" if path else name)

    def walk_field(field, path):
        if not isinstance(field, dict):
            out.append(f"{path}: a field schema must be an object")
            return
        one_of = field.get("oneOf")
        if isinstance(one_of, list):
            if not all(isinstance(a, dict) and isinstance(a.get("const"), (int, float))
                       and not isinstance(a.get("const"), bool) for a in one_of):
                out.append(f"{path}: oneOf alternatives must have number values")
            return
        ty = field.get("type")
        if ty in ("boolean", "number", "integer"):
            return
        if ty == "string":
            if "contentEncoding" in field and field["contentEncoding"] != "base64":
                out.append(f"{path}: unsupported contentEncoding {field['contentEncoding']!r}")
            return
        if ty == "object":
            walk_object(field, path)
            return
        if ty == "array":
            items = field.get("items")
            if not isinstance(items, dict):
                out.append(f"{path}: an array needs items with a type")
                return
            ity = items.get("type")
            if ity in ("boolean", "number", "integer"):
                return
            if ity == "string":
                if items.get("contentEncoding") is not None:
                    out.append(f"{path}: string array items cannot have a contentEncoding")
                return
            if ity == "object":
                walk_object(items, path)
                return
            out.append(f"{path}: unsupported type {ity!r} for array items")
            return
        out.append(f"{path}: unsupported type {ty!r}")

    walk_object(schema, "")
    return out


def chunk_problems(path, summary):
    """Every chunk holds messages and its time range is theirs: the chunk records of a linear
    read, and the summary's chunk indexes (each chunk read again at its offset)."""
    out = []

    def check(chunk, where):
        times = [r.log_time for r in breakup_chunk(chunk, validate_crc=True)
                 if isinstance(r, Message)]
        if not times:
            out.append(f"{where}: a chunk without messages (time range "
                       f"{chunk.message_start_time}..{chunk.message_end_time})")
            return None
        return min(times), max(times)

    with open(path, "rb") as f:
        for i, rec in enumerate(r for r in StreamReader(f, emit_chunks=True).records
                                if isinstance(r, Chunk)):
            got = check(rec, f"chunk {i}")
            if got and got != (rec.message_start_time, rec.message_end_time):
                out.append(f"chunk {i}: time range {rec.message_start_time}..{rec.message_end_time}"
                           f" but its messages span {got[0]}..{got[1]}")
    if summary is not None:
        with open(path, "rb") as f:
            for idx in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
                f.seek(idx.chunk_start_offset)
                rec = next(StreamReader(f, skip_magic=True, emit_chunks=True).records)
                where = f"chunk index at offset {idx.chunk_start_offset}"
                got = check(rec, where) if isinstance(rec, Chunk) else None
                if got and got != (idx.message_start_time, idx.message_end_time):
                    out.append(f"{where}: time range {idx.message_start_time}.."
                               f"{idx.message_end_time} but its messages span {got[0]}..{got[1]}")
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("file")
    parser.add_argument("--expect-topic", action="append", default=[], metavar="T",
                        help="fail unless topic T has at least one message (repeatable)")
    args = parser.parse_args()

    problems = []
    try:
        with open(args.file, "rb") as f:
            summary = make_reader(f).get_summary()
        with open(args.file, "rb") as f:
            linear = list(NonSeekingReader(f, validate_crcs=True).iter_messages(
                log_time_order=False))
        with open(args.file, "rb") as f:
            reader = make_reader(f)
            indexed_counts = {}
            for _, channel, _ in reader.iter_messages(log_time_order=False):
                indexed_counts[channel.id] = indexed_counts.get(channel.id, 0) + 1
            metadata = [m.name for m in reader.iter_metadata()]
    except Exception as e:  # the reader raises many types on damaged files
        print(f"check_mcap: {args.file}: cannot read: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(2)

    channels = {}
    validators = {}
    per_channel_problems = {}
    last_time = None
    out_of_order = 0
    for schema, channel, message in linear:
        entry = channels.setdefault(channel.id, {
            "id": channel.id,
            "topic": channel.topic,
            "schema": schema.name if schema else "",
            "schema_encoding": schema.encoding if schema else "",
            "message_encoding": channel.message_encoding,
            "messages": 0,
        })
        entry["messages"] += 1
        if last_time is not None and message.log_time < last_time:
            out_of_order += 1
            if out_of_order <= MAX_PROBLEMS_PER_CHANNEL:
                problems.append(f"{channel.topic}: log_time {message.log_time} ns is earlier "
                                f"than the previous message's {last_time} ns")
        last_time = message.log_time if last_time is None else max(last_time, message.log_time)

        if channel.message_encoding != "json":
            continue

        def problem(text):
            n = per_channel_problems.get(channel.id, 0) + 1
            per_channel_problems[channel.id] = n
            if n <= MAX_PROBLEMS_PER_CHANNEL:
                problems.append(f"{channel.topic} (log_time {message.log_time}): {text}")

        if channel.id not in validators:
            validators[channel.id] = None
            if schema is None or schema.encoding != "jsonschema":
                problem("a json channel needs a schema with encoding jsonschema")
            else:
                try:
                    schema_doc = json.loads(schema.data, parse_constant=reject_constant)
                    for p in foxglove_schema_problems(schema_doc):
                        problem(f"schema `{schema.name}` would be refused by Foxglove's "
                                f"parser (the topic is dropped): {p}")
                    cls = jsonschema.validators.validator_for(schema_doc)
                    cls.check_schema(schema_doc)
                    validators[channel.id] = cls(schema_doc)
                except Exception as e:
                    problem(f"schema `{schema.name}` is not a valid JSON Schema: {e}")
        try:
            doc = json.loads(message.data, parse_constant=reject_constant)
        except ValueError as e:
            problem(f"not valid JSON: {e}")
            continue
        validator = validators[channel.id]
        if validator is not None:
            for error in validator.iter_errors(doc):
                path = "/".join(str(p) for p in error.absolute_path) or "(root)"
                problem(f"does not match schema `{schema.name}` at {path}: {error.message}")

    for cid, n in per_channel_problems.items():
        if n > MAX_PROBLEMS_PER_CHANNEL:
            problems.append(f"{channels[cid]['topic']}: {n - MAX_PROBLEMS_PER_CHANNEL} more "
                            "problems not shown")
    if out_of_order > MAX_PROBLEMS_PER_CHANNEL:
        problems.append(f"{out_of_order - MAX_PROBLEMS_PER_CHANNEL} more out-of-order messages")

    linear_counts = {cid: c["messages"] for cid, c in channels.items()}
    if summary is None:
        problems.append("no summary section (the writer did not finish; "
                        "run `coload recover IN OUT`)")
    else:
        for cid, ch in summary.channels.items():
            if cid not in channels:
                sch = summary.schemas.get(ch.schema_id)
                channels[cid] = {"id": cid, "topic": ch.topic,
                                 "schema": sch.name if sch else "",
                                 "schema_encoding": sch.encoding if sch else "",
                                 "message_encoding": ch.message_encoding, "messages": 0}
        stats = summary.statistics
        if stats is None:
            problems.append("the summary has no statistics record")
        else:
            stat_counts = {k: v for k, v in stats.channel_message_counts.items() if v}
            if stat_counts != linear_counts:
                problems.append(f"statistics count {stat_counts} but the file holds "
                                f"{linear_counts} messages per channel id")
            if stats.message_count != len(linear):
                problems.append(f"statistics say {stats.message_count} messages, "
                                f"the file holds {len(linear)}")
        if indexed_counts != linear_counts:
            problems.append(f"the indexed read finds {indexed_counts} messages per channel id, "
                            f"the linear read {linear_counts}")

    try:
        problems.extend(chunk_problems(args.file, summary))
    except Exception as e:  # a damaged chunk
        problems.append(f"cannot read the chunks: {type(e).__name__}: {e}")

    for topic in args.expect_topic:
        if not any(c["topic"] == topic and c["messages"] > 0 for c in channels.values()):
            problems.append(f"expected topic {topic} has no messages")

    times = [m.log_time for _, _, m in linear]
    report = {
        "file": args.file,
        "has_summary": summary is not None,
        "message_count": len(linear),
        "time_range_ns": [min(times), max(times)] if times else None,
        "channels": sorted(channels.values(), key=lambda c: c["id"]),
        "metadata": metadata,
        "problems": problems,
    }
    json.dump(report, sys.stdout, indent=2)
    sys.stdout.write("\n")
    for p in problems:
        print(f"check_mcap: {args.file}: {p}", file=sys.stderr)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
