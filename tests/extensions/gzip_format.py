"""A schedule file format outside the package: the JSON document, gzip-compressed (.jgz).
Uses only the public API (demol_compiler.schedule)."""

import gzip

from demol_compiler.schedule import ScheduleFileError, ScheduleFormat, schedule_from_json, schedule_to_json


def _write(schedule, path):
    with gzip.open(path, "wt", encoding="utf-8") as handle:
        handle.write(schedule_to_json(schedule))


def _read(path):
    try:
        with gzip.open(path, "rb") as handle:
            data = handle.read()
    except (OSError, EOFError) as exc:
        raise ScheduleFileError(f"{path}: not a gzip-compressed schedule ({exc})") from None
    return schedule_from_json(data, path)


def _sniff(head, path):
    return head.startswith(b"\x1f\x8b")


FORMAT = ScheduleFormat(name="json-gzip", suffixes=(".jgz",), write=_write, read=_read, sniff=_sniff,
                        description="the JSON document, gzip-compressed")
