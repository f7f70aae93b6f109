"""The wearing joint: contact on each of its surfaces over a cycle, and wear over many cycles."""
from .model import Joint, SurfaceFrames, WearSurface, two_layer_joint
from .simulation import CycleDamage, Simulation, WearState, accumulate_cycle, apply_step, initial_state, simulate

__all__ = ['CycleDamage', 'Joint', 'Simulation', 'SurfaceFrames', 'WearState', 'WearSurface', 'accumulate_cycle',
           'apply_step', 'initial_state', 'simulate', 'two_layer_joint']
