"""Elastic-foundation contact: elements, ray casting, clearance, pressure laws, the pair, the static solve."""
from .elements import ContactElements, grid_elements, surface_thickness, triangle_elements
from .pair import ContactPair, FrameResult, Summary, TargetLayer, summarise
from .pressure import Material, pressure_mpa
from .static_solve import StaticCase, StaticOutcome, build_pair, solve_static

__all__ = ['ContactElements', 'ContactPair', 'FrameResult', 'Material', 'StaticCase', 'StaticOutcome', 'Summary',
           'TargetLayer', 'build_pair', 'grid_elements', 'pressure_mpa', 'solve_static', 'summarise',
           'surface_thickness', 'triangle_elements']
