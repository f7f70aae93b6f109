"""The study figures the report adds to a run's own: the sweep's tornado plot and the
comparison's measured-against-model bars. PNG bytes, drawn off-screen."""
import io

import numpy as np

from .plan import NOMINAL


def _figure(rows: int, width=7.5, height_each=3.2):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(rows, 1, figsize=(width, height_each * rows), dpi=100, squeeze=False)
    return figure, axes[:, 0]


def _png(figure) -> bytes:
    import matplotlib.pyplot as plt
    buffer = io.BytesIO()
    figure.savefig(buffer, format='png')
    plt.close(figure)
    return buffer.getvalue()


def tornado(table: list[dict], quantity: str = 'max_damage_mm') -> bytes | None:
    """Per surface, each parameter's range of change from nominal (%), widest at the top."""
    surfaces = list(dict.fromkeys(r['surface'] for r in table))
    chosen = [r for r in table if r['quantity'] == quantity and r['run'] != NOMINAL]
    if not chosen:
        return None
    figure, axes = _figure(len(surfaces))
    for ax, surface in zip(axes, surfaces):
        spans = {}
        for row in (r for r in chosen if r['surface'] == surface):
            spans.setdefault(row['parameter'], []).append((row['change_percent'], row['value']))
        order = sorted(spans, key=lambda p: max(abs(c) for c, _ in spans[p]))
        for y, parameter in enumerate(order):
            changes = [c for c, _ in spans[parameter]]
            low, high = min(0.0, *changes), max(0.0, *changes)
            ax.barh(y, high - low, left=low, color='#4878a8' if abs(high) >= abs(low) else '#c8553d')
            for change, value in spans[parameter]:
                ax.annotate(value, (change, y), fontsize=7, ha='center', va='center', color='black')
        ax.set_yticks(range(len(order)), order, fontsize=8)
        ax.axvline(0.0, color='black', lw=0.8)
        ax.set_xlabel(f'change of {quantity} from the nominal run (%)')
        ax.set_title(f'{surface}: sensitivity of {quantity}')
        ax.grid(axis='x', alpha=0.3)
    figure.tight_layout()
    return _png(figure)


def comparison_bars(result: dict) -> bytes:
    """Per surface and quantity: the measured and the model mean per compartment, with the RMSE."""
    from .compare import QUANTITIES
    panels = [(s, q) for s in result['surfaces'] for q in QUANTITIES]
    figure, axes = _figure(len(panels), height_each=2.6)
    for ax, (surface, quantity) in zip(axes, panels):
        groups = result['surfaces'][surface]['groups']
        names = list(groups)
        x = np.arange(len(names))
        measured = [groups[g][quantity]['measured_mean'] for g in names]
        model = [groups[g][quantity]['model_mean'] for g in names]
        rmse = [groups[g][quantity]['rmse'] for g in names]
        ax.bar(x - 0.2, measured, 0.4, label='measured', color='#888888')
        ax.bar(x + 0.2, model, 0.4, yerr=rmse, capsize=3, label='model (RMSE bar)', color='#4878a8')
        ax.set_xticks(x, names)
        ax.set_ylabel(QUANTITIES[quantity])
        ax.set_title(f'{surface}: {QUANTITIES[quantity]}, mean over the aligned frames')
        ax.legend(fontsize=8)
    figure.tight_layout()
    return _png(figure)
