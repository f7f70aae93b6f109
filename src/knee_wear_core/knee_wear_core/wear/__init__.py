"""Damage laws over a cycle: Archard wear, creep, crossing motion, heating, sliding velocity, worn geometry."""
from .archard import archard_depth_mm, sliding_distance_m
from .creep import creep_depth_mm, creep_increment_mm, mean_pressure_mpa
from .crossing import CrossShearWearLaw, crossing, wang_factor
from .cycle import Cycle, Frame
from .heat import HeatCondition, HeatResult, temperature_rise
from .sliding_velocity import frame_durations_s, sliding_velocity
from .worn import DamageSummary, export_worn, summarise_damage, surface_report, worn_mesh

__all__ = ['CrossShearWearLaw', 'Cycle', 'DamageSummary', 'Frame', 'HeatCondition', 'HeatResult',
           'archard_depth_mm', 'creep_depth_mm', 'creep_increment_mm', 'crossing', 'export_worn',
           'frame_durations_s', 'mean_pressure_mpa', 'sliding_distance_m', 'sliding_velocity', 'summarise_damage',
           'surface_report', 'temperature_rise', 'wang_factor', 'worn_mesh']
