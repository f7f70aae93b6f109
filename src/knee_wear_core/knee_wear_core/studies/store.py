"""A sweep's DIR: one folder per finished run, each appearing whole or not at all.

A run's files are written into a hidden folder beside the others and renamed into place with
summary.json complete inside it, so a folder named after a run always holds a finished run; an
interrupted write leaves only a hidden '.partial' folder, removed at the next start. The rename
also makes a run stored once: a second copy (a run redone after its worker died having
finished) finds the folder taken and is dropped."""
import json
import os
import shutil
import uuid
from pathlib import Path

SUMMARY = 'summary.json'
LOG = 'sweep_log.jsonl'
PARTIAL = '.partial-'


def finished(out: Path, name: str) -> bool:
    """The run's folder is there and its summary reads."""
    try:
        json.loads((Path(out) / name / SUMMARY).read_text())
    except (OSError, ValueError):
        return False
    return True


def clear_partials(out: Path) -> int:
    """Remove what interrupted writes left; returns how many."""
    out = Path(out)
    found = [p for p in out.glob(PARTIAL + '*') if p.is_dir()] if out.is_dir() else []
    for path in found:
        shutil.rmtree(path, ignore_errors=True)
    return len(found)


def store(out: Path, name: str, files: dict[str, bytes], worker: str = '') -> bool:
    """Write the run's files (summary.json last) and rename them into out/name; False if it was there."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    partial = out / f'{PARTIAL}{name}-{uuid.uuid4().hex[:8]}'
    partial.mkdir()
    for file_name in sorted(files, key=lambda f: f == SUMMARY):
        with open(partial / file_name, 'wb') as stream:
            stream.write(files[file_name])
            stream.flush()
            os.fsync(stream.fileno())
    try:
        os.rename(partial, out / name)
    except OSError:
        if finished(out, name):
            shutil.rmtree(partial, ignore_errors=True)
            return False
        raise
    with open(out / LOG, 'a') as log:
        log.write(json.dumps({'run': name, 'worker': worker}) + '\n')
    return True


def read_summary(out: Path, name: str) -> dict:
    return json.loads((Path(out) / name / SUMMARY).read_text())
