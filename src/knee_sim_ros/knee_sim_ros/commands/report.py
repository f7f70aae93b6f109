"""`knee-sim report DIR`: a run, sweep or comparison folder as one self-contained HTML page."""
import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('folder', metavar='DIR', help='a simulate/run output, a sweep or a comparison folder')
    parser.add_argument('--out', metavar='FILE', help='the page (default: DIR/report.html)')


def run(args) -> int:
    from pathlib import Path

    from knee_wear_core.studies import page
    out = Path(args.out) if args.out else Path(args.folder) / 'report.html'
    text = page.build(args.folder)
    partial = out.with_name(out.name + '.partial')
    partial.write_text(text)
    partial.replace(out)
    print(out)
    return 0
