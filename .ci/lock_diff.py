"""Print `make test-latest`'s result line: date, pass/fail, versions that differ from the lock.

Usage: python .ci/lock_diff.py LOCKFILE PYTEST_EXIT_CODE PYTEST_LAST_LINE
"""

import datetime
import importlib.metadata
import re
import sys


def main() -> None:
    lock_path, rc, last_line = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    locked = {}
    with open(lock_path, encoding="utf-8") as lock:
        lines = lock.read().splitlines()
    for line in lines:
        m = re.match(r"^([A-Za-z0-9_.\-]+)==([^\s;]+)", line)
        if m:
            locked[m.group(1).lower().replace("_", "-")] = m.group(2)
    moved = []
    for name, version in sorted(locked.items()):
        try:
            now = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            continue  # an extra the latest venv does not install (ray)
        if now != version:
            moved.append(f"{name} {version} -> {now}")
    verdict = "PASS" if rc == 0 else f"FAIL (pytest exit {rc})"
    print(f"test-latest {datetime.date.today().isoformat()}: {verdict}: {last_line.strip()}")
    print("newer than the lock: " + (", ".join(moved) if moved else "none"))


if __name__ == "__main__":
    main()
