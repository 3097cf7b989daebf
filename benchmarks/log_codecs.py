"""How small the study's step logs get with each Parquet codec, full and compact (float32).

Reads step logs of a finished study (``make study``'s ``study-results/logs``; by default
every 15th, a mix of populations, methods and lengths), writes each again in memory with
each codec, and prints the total size against the codec of the logs as written (pandas'
default: snappy), with the time to write and read them on one core:

    .venv/bin/python benchmarks/log_codecs.py [--study study-results] [--every 15]

``byte_stream_split`` is Parquet's encoding that stores the bytes of floats by position
(all first bytes, then all second bytes, ...), so that a general codec finds the slowly
varying high bytes of a smooth signal.
"""

from __future__ import annotations

import argparse
import io
import time
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from threadpoolctl import threadpool_limits

CODECS: dict[str, dict[str, object]] = {
    "snappy (pandas default)": {"compression": "snappy"},
    "zstd level 1": {"compression": "zstd", "compression_level": 1},
    "zstd level 3": {"compression": "zstd", "compression_level": 3},
    "zstd level 9": {"compression": "zstd", "compression_level": 9},
    "zstd 1 + byte_stream_split": {
        "compression": "zstd",
        "compression_level": 1,
        "use_byte_stream_split": "floats",
    },
    "zstd 3 + byte_stream_split": {
        "compression": "zstd",
        "compression_level": 3,
        "use_byte_stream_split": "floats",
    },
    "zstd 9 + byte_stream_split": {
        "compression": "zstd",
        "compression_level": 9,
        "use_byte_stream_split": "floats",
    },
}


def _write(table: pa.Table, options: dict[str, object]) -> bytes:
    options = dict(options)
    if options.get("use_byte_stream_split") == "floats":
        options["use_byte_stream_split"] = [
            f.name for f in table.schema if pa.types.is_floating(f.type)
        ]
        # A column in byte_stream_split must not be dictionary-encoded.
        options["use_dictionary"] = [
            f.name for f in table.schema if not pa.types.is_floating(f.type)
        ]
    sink = io.BytesIO()
    pq.write_table(table, sink, **options)  # type: ignore[arg-type]
    return sink.getvalue()


def main() -> None:
    """Measure every codec on the chosen logs and print one table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=Path("study-results"))
    parser.add_argument("--every", type=int, default=15, help="take every N-th log")
    args = parser.parse_args()
    paths = sorted((args.study / "logs").glob("*.parquet"))[:: args.every]
    if not paths:
        raise SystemExit(f"{args.study / 'logs'}: no step logs; run `make study` first")
    on_disk = sum(p.stat().st_size for p in paths)
    logs = [pd.read_parquet(p) for p in paths]
    rows = sum(len(log) for log in logs)
    print(f"{len(paths)} logs of {args.study}, {rows} rows, {on_disk / 1e6:.1f} MB on disk")
    print("| logs | codec | MB | of snappy full | write ms/log | read ms/log |")
    print("| --- | --- | --- | --- | --- | --- |")
    reference = None
    for kind in ("full", "compact"):
        tables = []
        for log in logs:
            if kind == "compact":
                floats = log.select_dtypes("float64").columns
                log = log.astype(dict.fromkeys(floats, "float32"))
            tables.append(pa.Table.from_pandas(log, preserve_index=False))
        for name, options in CODECS.items():
            started = time.perf_counter()
            blobs = [_write(t, options) for t in tables]
            wrote = time.perf_counter() - started
            started = time.perf_counter()
            back = [pq.read_table(io.BytesIO(b)) for b in blobs]
            read = time.perf_counter() - started
            assert all(a.equals(b) for a, b in zip(tables, back, strict=True))
            size = sum(len(b) for b in blobs)
            reference = reference or size
            print(
                f"| {kind} | {name} | {size / 1e6:.2f} | {size / reference:.2f} | "
                f"{1e3 * wrote / len(paths):.0f} | {1e3 * read / len(paths):.0f} |"
            )


if __name__ == "__main__":
    with threadpool_limits(limits=1):
        main()
