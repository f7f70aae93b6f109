"""`knee-sim report DIR`: a run, a sweep or a comparison as one HTML page that needs nothing
else to open: figures embedded as base64 PNG, styles inline, no link to fetch.

It shows what went in (parameters, and every input file's name, sha256 and the NOTICE of the
data it was made from), what came out (summary, maps, cycle plots, sweep table with a tornado
plot, comparison scores), and checks on opening that every figure decoded and has its size
(a banner names any that did not)."""
import base64
import hashlib
import html
import json
import re
import struct
from pathlib import Path

from ..errors import require
from . import figures, store, table
from .compare import to_markdown as comparison_markdown
from .plan import Run

DATA = Path(__file__).resolve().parents[1] / 'data'
STYLE = """body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;font-size:13px;margin:0.5em 0}td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}
th{background:#eee}td:first-child,th:first-child{text-align:left}figure{display:inline-block;margin:0.5em}
figcaption{font-size:12px;color:#555}pre{background:#f6f6f6;padding:0.5em;overflow-x:auto;font-size:12px}
#figure-check-failed{background:#c8553d;color:white;padding:0.5em}"""
CHECK = """<script>
window.addEventListener('load', function () {
  var report = [];
  document.querySelectorAll('img.figure').forEach(function (img) {
    var entry = {id: img.id, complete: img.complete, natural: [img.naturalWidth, img.naturalHeight],
                 expected: [+img.dataset.width, +img.dataset.height],
                 shown: [Math.round(img.getBoundingClientRect().width), Math.round(img.getBoundingClientRect().height)]};
    try {
      var canvas = document.createElement('canvas');
      canvas.width = img.naturalWidth; canvas.height = img.naturalHeight;
      var context = canvas.getContext('2d'); context.drawImage(img, 0, 0);
      var pixels = context.getImageData(0, 0, canvas.width, canvas.height).data, distinct = {}, count = 0;
      for (var i = 0; i < pixels.length && count < 3; i += 4 * 97) {
        var key = pixels[i] + ',' + pixels[i + 1] + ',' + pixels[i + 2];
        if (!(key in distinct)) { distinct[key] = 1; count++; }
      }
      entry.colours = count;
    } catch (error) { entry.colours = -1; }
    entry.ok = entry.complete && entry.natural[0] === entry.expected[0] && entry.natural[1] === entry.expected[1]
               && entry.shown[0] > 0 && entry.colours > 1;
    report.push(entry);
  });
  document.getElementById('figure-check').textContent = JSON.stringify(report);
  var failed = report.filter(function (e) { return !e.ok; });
  if (failed.length) {
    var banner = document.getElementById('figure-check-failed');
    banner.hidden = false;
    banner.textContent = failed.length + ' of ' + report.length + ' figures did not render: ' +
                         failed.map(function (e) { return e.id; }).join(', ');
  }
});
</script>"""


class Page:
    def __init__(self, title: str):
        self.title, self.parts, self.figures = title, [], 0

    def heading(self, text: str, level: int = 2) -> None:
        self.parts.append(f'<h{level}>{html.escape(text)}</h{level}>')

    def text(self, text: str) -> None:
        self.parts.append(f'<p>{html.escape(text)}</p>')

    def pre(self, text: str) -> None:
        self.parts.append(f'<pre>{html.escape(text)}</pre>')

    def table(self, head: list, rows: list) -> None:
        cells = ''.join(f'<th>{html.escape(str(h))}</th>' for h in head)
        body = ''.join('<tr>' + ''.join(f'<td>{html.escape(_cell(v))}</td>' for v in row) + '</tr>' for row in rows)
        self.parts.append(f'<table><tr>{cells}</tr>{body}</table>')

    def figure(self, png: bytes, caption: str) -> None:
        width, height = png_size(png)
        self.figures += 1
        data = base64.b64encode(png).decode()
        self.parts.append(f'<figure><img class="figure" id="figure-{self.figures}" data-width="{width}" '
                          f'data-height="{height}" width="{width}" height="{height}" alt="{html.escape(caption)}" '
                          f'src="data:image/png;base64,{data}"><figcaption>{html.escape(caption)}</figcaption></figure>')

    def markdown_table(self, text: str) -> None:
        """A pipe table as made by the table and compare modules."""
        rows = [[c.strip() for c in line.strip().strip('|').split('|')] for line in text.splitlines()
                if line.startswith('|') and not re.fullmatch(r'\|(-+\|)+', line.strip())]
        if rows:
            self.table(rows[0], rows[1:])

    def html(self) -> str:
        return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(self.title)}</title>'
                f'<style>{STYLE}</style></head><body><h1>{html.escape(self.title)}</h1>'
                f'<div id="figure-check-failed" hidden></div>{"".join(self.parts)}'
                f'<pre id="figure-check" hidden></pre>{CHECK}</body></html>\n')


def _cell(value) -> str:
    return f'{value:.6g}' if isinstance(value, float) else str(value)


def png_size(png: bytes) -> tuple[int, int]:
    require(png[:8] == b'\x89PNG\r\n\x1a\n', 'not a PNG')
    return struct.unpack('>II', png[16:24])


def build(folder) -> str:
    """The page of a sweep (sweep.json), a comparison (comparison.json) or a run (summary.json)."""
    folder = Path(folder)
    if (folder / 'sweep.json').is_file():
        return sweep_page(folder)
    if (folder / 'comparison.json').is_file():
        return comparison_page(folder)
    require((folder / 'summary.json').is_file(),
            f'{folder}: not a run, sweep or comparison folder (no summary.json, sweep.json or comparison.json)')
    page = Page(f'knee-sim run: {folder.name}')
    run_section(page, folder)
    provenance(page, _inputs(folder))
    return page.html()


def run_section(page: Page, folder: Path) -> None:
    summary = json.loads((folder / 'summary.json').read_text())
    page.heading('Result')
    page.text(f'mode {summary["mode"]}, {summary["steps"]} steps, {summary["cycles"]:,.0f} cycles, '
              f'{summary["frames"]} frames analysed')
    keys = list(table.QUANTITIES)
    page.table(['surface', 'compartment'] + [f'{table.QUANTITIES[k][0]} ({table.QUANTITIES[k][1]})' for k in keys],
               [[s, c] + [v[k] for k in keys] for s, entry in summary['surfaces'].items()
                for c, v in [('total', entry), *entry['compartments'].items()]])
    if (folder / 'parameters.json').is_file():
        page.heading('Parameters')
        parameters = json.loads((folder / 'parameters.json').read_text())
        page.table(['parameter', 'value'], sorted(parameters.items()))
    pictures = sorted(folder.glob('*.png'))
    if pictures:
        page.heading('Maps and cycle plots')
        for path in pictures:
            page.figure(path.read_bytes(), path.stem.replace('_', ' '))


def sweep_page(folder: Path) -> str:
    record = json.loads((folder / 'sweep.json').read_text())
    runs = [Run(r['name'], tuple(tuple(c) for c in r['changes']), r['parameter'], r['value']) for r in record['runs']]
    page = Page(f'knee-sim sweep: {folder.name}')
    finished = [r.name for r in runs if store.finished(folder, r.name)]
    page.text(f'{len(finished)} of {len(runs)} runs finished; varied: {", ".join(record["vary"])}; '
              f'{"every combination" if record.get("grid") else "one at a time"}')
    if record.get('failed'):
        page.heading('Failed runs')
        page.table(['run', 'error'], sorted(record['failed'].items()))
    rows = table.rows(runs, folder)
    if rows:
        page.heading('Change from the nominal run')
        for quantity in ('max_damage_mm', 'damaged_area_mm2'):
            png = figures.tornado(rows, quantity)
            if png:
                page.figure(png, f'tornado plot: {quantity}')
        for block in table.to_markdown(rows).split('### ')[1:]:
            page.heading(f'Sweep table: {block.splitlines()[0]}', 3)
            page.markdown_table(block)
    page.heading('Nominal parameters')
    page.table(['parameter', 'value'], sorted(record['base'].items()))
    if store.finished(folder, 'nominal'):
        page.heading('The nominal run', 2)
        run_section(page, folder / 'nominal')
    provenance(page, [Path(record['bag'])])
    return page.html()


def comparison_page(folder: Path) -> str:
    result = json.loads((folder / 'comparison.json').read_text())
    page = Page(f'knee-sim compare: {Path(result["run"]).name} against {Path(result["measured"]).name}')
    page.heading('Scores (seed 002 Table 3 layout)')
    page.markdown_table(comparison_markdown(result))
    for surface, entry in result['surfaces'].items():
        if 'kinematics' in entry:
            k = entry['kinematics']
            page.text(f'{surface} kinematics RMS: translation {k["translation_rms_mm"]:.3f} mm, '
                      f'rotation {k["rotation_rms_deg"]:.3f} deg over {k["frames"]} frames')
    page.figure(figures.comparison_bars(result), 'measured and model, per compartment')
    run = Path(result['run'])
    if (run / 'summary.json').is_file():
        page.heading('The run')
        run_section(page, run)
    provenance(page, _inputs(run) + [Path(result['measured'])])
    return page.html()


def _inputs(run_folder: Path) -> list[Path]:
    parameters = run_folder / 'parameters.json'
    if parameters.is_file():
        return [Path(json.loads(parameters.read_text())['bag'])]
    return []


def provenance(page: Page, inputs: list[Path]) -> None:
    """Each input bag's files with their sha256, its sources, and the NOTICE of each data folder named."""
    page.heading('Inputs and provenance')
    if not inputs:
        page.text('the folder does not say which bag it was made from')
    notices = {}
    for bag in inputs:
        files = sorted(bag.iterdir()) if bag.is_dir() else [bag]
        page.table(['file', 'bytes', 'sha256'], [[str(f), f.stat().st_size, sha256(f)] for f in files if f.is_file()])
        for source in _sources(bag):
            page.pre(source)
            for folder in re.findall(r'data/([\w-]+)/', source):
                notice = DATA / folder / 'NOTICE.md'
                if notice.is_file():
                    notices[folder] = notice
    for folder, notice in sorted(notices.items()):
        page.heading(f'NOTICE of data/{folder}', 3)
        page.table(['file', 'sha256'], [[f'data/{folder}/NOTICE.md', sha256(notice)]])
        page.pre(notice.read_text())


def _sources(bag: Path) -> list[str]:
    from ..bagio import open_bag
    try:
        sources = open_bag(bag).metadata.get('sources', [])
    except Exception as error:  # noqa: BLE001 (a missing or damaged input is shown, not fatal to the page)
        return [f'{bag}: cannot be read ({error})']
    return [str(s) for s in (sources if isinstance(sources, list) else [sources])]


def sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, 'rb') as stream:
        for block in iter(lambda: stream.read(1 << 20), b''):
            digest.update(block)
    return digest.hexdigest()
