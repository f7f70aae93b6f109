"""`knee-sim compare RUN MEASURED`: a run's per-frame contact scored against a measured bag.

RUN is a `knee-sim simulate` or `knee-sim run` output folder; MEASURED a bag with
/knee_sim/measured/<surface>/summary (docs/streams.md). Writes comparison.json and comparison.md."""
import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('run', metavar='RUN', help='output folder of knee-sim simulate or knee-sim run')
    parser.add_argument('measured', metavar='MEASURED', help='measured contact bag (folder or .mcap)')
    parser.add_argument('--out', metavar='DIR', help='where comparison.json/.md go (default: RUN/comparison)')


def run(args) -> int:
    from pathlib import Path

    from knee_wear_core.run.report import write_json
    from knee_wear_core.studies import compare, series
    result = compare.compare(series.read_run(args.run), series.read_measured(args.measured))
    result.update(run=str(Path(args.run).resolve()), measured=str(Path(args.measured).resolve()))
    out = Path(args.out) if args.out else Path(args.run) / 'comparison'
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / 'comparison.json', result)
    text = compare.to_markdown(result)
    (out / 'comparison.md').write_text(text)
    print(text, end='')
    print(out / 'comparison.json')
    return 0
