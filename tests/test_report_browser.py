"""knee-sim report: the page of a sweep (and of a comparison) opened in headless Chromium, a
screenshot taken, and every figure checked as the browser drew it: decoded, at its PNG's size,
not blank. Skipped, with the reason in the summary, where no Chromium is installed."""
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from test_compare import made_up_pair

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
BROWSER = next((shutil.which(n) for n in ('chromium', 'chromium-browser', 'google-chrome') if shutil.which(n)), None)
needs_browser = pytest.mark.skipif(BROWSER is None, reason='no Chromium on PATH: the browser test of the report '
                                                           'is skipped (apt-get install chromium; .ci/run does)')
FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync',
         '--virtual-time-budget=10000']


def browser(tmp_path, page: Path, *extra) -> subprocess.CompletedProcess:
    profile = tmp_path / f'profile-{len(list(tmp_path.glob("profile-*")))}'
    done = subprocess.run([BROWSER, *FLAGS, f'--user-data-dir={profile}', *extra, page.resolve().as_uri()],
                          capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]
    return done


def figure_check(tmp_path, page: Path) -> list[dict]:
    dom = browser(tmp_path, page, '--dump-dom').stdout
    found = re.search(r'<pre id="figure-check"[^>]*>([^<]*)</pre>', dom)
    assert found and found.group(1), 'the page did not run its figure check'
    return json.loads(found.group(1).replace('&quot;', '"'))


def report(folder) -> Path:
    done = subprocess.run([str(BIN / 'knee-sim'), 'report', str(folder)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return Path(done.stdout.strip().splitlines()[-1])


@pytest.fixture(scope='module')
def sweep_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp('sweep') / 'study'
    done = subprocess.run([str(BIN / 'knee-sim'), 'sweep', str(REPO / 'bags' / 'force5_patellofemoral'),
                           '--set', 'grid_per_compartment=8', '--set', 'steps=1', '--set', 'frames_per_cycle=21',
                           '--vary', 'pose_offset_z_deg=-1,1', '--jobs', '1', '--out', str(out)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return out


def test_the_sweep_page_is_self_contained_and_says_its_provenance(sweep_folder):
    text = report(sweep_folder).read_text()
    assert not re.search(r'(src|href)="(https?:)?//', text), 'nothing fetched from a network'
    assert 'tornado plot: max_damage_mm' in text and 'pose_offset_z_deg' in text
    mcap = REPO / 'bags' / 'force5_patellofemoral' / 'force5_patellofemoral_0.mcap'
    import hashlib
    assert hashlib.sha256(mcap.read_bytes()).hexdigest() in text
    assert 'NOTICE of data/profiles' in text and 'Apache' in text


@needs_browser
def test_every_figure_of_the_sweep_page_renders_in_chromium(tmp_path, sweep_folder):
    page = report(sweep_folder)
    checks = figure_check(tmp_path, page)
    assert len(checks) >= 2 + 6     # two tornado plots, the nominal run's maps and cycle plots
    assert all(c['ok'] for c in checks), [c for c in checks if not c['ok']]
    assert all(c['natural'] == c['expected'] == c['shown'] for c in checks)
    shot = tmp_path / 'report.png'
    browser(tmp_path, page, f'--screenshot={shot}', '--window-size=1200,1800', '--hide-scrollbars')
    from PIL import Image
    with Image.open(shot) as image:
        assert image.size == (1200, 1800)
        colours = image.convert('RGB').getcolors(maxcolors=1 << 20)
        assert colours is not None and len(colours) > 100, 'the screenshot shows figures, not a blank page'
    print(f'screenshot: {shot}')


@needs_browser
def test_the_figure_check_sees_a_broken_figure(tmp_path):
    """The check can fail: a comparison page with one figure's bytes cut short."""
    run, measured = made_up_pair(tmp_path)
    subprocess.run([str(BIN / 'knee-sim'), 'compare', str(run), str(measured), '--out', str(tmp_path / 'c')],
                   check=True, capture_output=True, timeout=120)
    page = report(tmp_path / 'c')
    assert all(c['ok'] for c in figure_check(tmp_path, page))
    text = page.read_text()
    start = text.index('base64,') + len('base64,')
    broken = tmp_path / 'broken.html'
    broken.write_text(text[:start + 200] + text[text.index('"', start):])
    checks = figure_check(tmp_path, broken)
    assert [c['ok'] for c in checks] == [False] + [True] * (len(checks) - 1)
