"""One sweep run, as a dask worker does it: `knee-sim simulate`'s pipeline in the worker process.

The run's files come back as bytes (the client stores them), so the workers need no filesystem
in common with the client: a cluster elsewhere runs the same sweep. contact_workers is 0: the
worker is one of J processes already, each its own core."""
import json
import os
import socket
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

from ..bagio import open_bag
from ..errors import InputError
from ..run import pipeline
from ..run.report import write_outputs

PARAMETERS = 'parameters.json'


def simulate_run(bag_path: str, parameters: dict) -> dict:
    """{'files': {name: bytes}, 'summary', 'worker'} or, for bad input, {'error': message}.

    Any other failure raises, so dask may retry it (its worker may have been at fault)."""
    start = time.perf_counter()
    try:
        config = pipeline.PipelineConfig.from_mapping({**parameters, 'contact_workers': 0})
        bag = open_bag(bag_path)
        joint = pipeline.build_joint(config)
        outcome = pipeline.simulate_bag(bag, config, joint)
    except InputError as error:
        return {'error': str(error)}
    summary = pipeline.summary(config, joint, outcome.state, outcome.frames)
    summary['wall_time_s'] = time.perf_counter() - start
    curves = outcome.cycle_summaries[-1] if outcome.cycle_summaries else None
    with tempfile.TemporaryDirectory(prefix='knee-sim-run-') as folder:
        written = write_outputs(folder, joint, outcome.state, summary, curves)
        files = {path.name: path.read_bytes() for path in written}
    files[PARAMETERS] = parameters_json(bag_path, config)
    return {'files': files, 'summary': summary, 'worker': f'{socket.gethostname()}:{os.getpid()}'}


def parameters_json(bag_path, config: pipeline.PipelineConfig) -> bytes:
    """parameters.json of a run folder: the bag (absolute) and every pipeline parameter."""
    return (json.dumps({'bag': str(Path(bag_path).resolve()), **asdict(config)}, indent=2, sort_keys=True)
            + '\n').encode()
