#!/usr/bin/python3
"""Writes a map of N references by repeating the references of a finished map, to measure
loading at scale (issue 15: a 1,000-reference map loads in seconds):

    /usr/bin/python3 scripts/replicate_map.py fountain.obscura 1000 big.obscura
    OBSCURA_BENCH_MAP=big.obscura build/obscura_bench --benchmark_filter=LoadMap

Copies are named NAME~K; the retrieval index still holds the originals only, so the copies
load like any reference but are never retrieved. Standard library only (sqlite3)."""
import os
import shutil
import sqlite3
import sys


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: replicate_map.py MAP COUNT OUT")
    source, out = sys.argv[1], sys.argv[3]
    try:
        count = int(sys.argv[2])
    except ValueError:
        sys.exit(f"COUNT: expected a whole number, got '{sys.argv[2]}'")
    if not os.path.isfile(source):
        sys.exit(f"{source}: no such map file")
    partial = out + ".partial"
    shutil.copyfile(source, partial)
    db = sqlite3.connect(partial)
    columns = [row[1] for row in db.execute("PRAGMA table_info(reference_images)") if row[1] != "reference_id"]
    names = [row[0] for row in db.execute("SELECT name FROM reference_images ORDER BY name")]
    if not names:
        sys.exit(f"{source}: the map holds no references")
    if count < len(names):
        sys.exit(f"COUNT: expected at least the map's {len(names)} references, got {count}")
    copied = ", ".join(columns[1:])
    with db:
        for k in range(count - len(names)):
            original = names[k % len(names)]
            db.execute(f"INSERT INTO reference_images (name, {copied}) SELECT ?, {copied} FROM reference_images "
                       "WHERE name = ?", (f"{original}~{k // len(names) + 1}", original))
            if sys.stderr.isatty() and k % 50 == 0:
                print(f"\r{len(names) + k + 1}/{count}", end="", file=sys.stderr)
    db.close()
    os.replace(partial, out)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    print(f"{out}: {count} references ({len(names)} distinct)")


if __name__ == "__main__":
    main()
