"""OpenSim's coordinate functions (the `function` of a TransformAxis), evaluated on arrays.

Each reader takes the XML element of the function and returns f(values) -> values, so a whole
motion is evaluated at once. The kinds are those OpenSim models use for joint couplings:
LinearFunction, Constant, SimmSpline and NaturalCubicSpline (natural cubic splines, linear beyond
the end knots as OpenSim extrapolates them), PiecewiseLinearFunction, PolynomialFunction and
MultiplierFunction (a scale on another function).
"""
import xml.etree.ElementTree as ET
from collections.abc import Callable

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import InputError, require

Function = Callable[[np.ndarray], np.ndarray]


def numbers(element: ET.Element | None, where: str) -> np.ndarray:
    """The whitespace-separated numbers of an element's text."""
    require(element is not None and element.text is not None, f'{where}: missing')
    try:
        return np.array([float(v) for v in element.text.split()])
    except ValueError:
        raise InputError(f'{where}: not a list of numbers: {element.text.strip()!r}') from None


def linear(element: ET.Element, where: str) -> Function:
    coefficients = numbers(element.find('coefficients'), f'{where}/coefficients')
    require(coefficients.size == 2, f'{where}/coefficients: LinearFunction needs slope and intercept')
    slope, intercept = coefficients
    return lambda q: slope * q + intercept


def constant(element: ET.Element, where: str) -> Function:
    value = float(numbers(element.find('value'), f'{where}/value')[0])
    return lambda q: np.full(np.shape(q), value)


def knots(element: ET.Element, where: str, fewest: int) -> tuple[np.ndarray, np.ndarray]:
    x, y = numbers(element.find('x'), f'{where}/x'), numbers(element.find('y'), f'{where}/y')
    require(x.size == y.size and x.size >= fewest, f'{where}: x and y need the same length, at least {fewest}')
    require(bool(np.all(np.diff(x) > 0)), f'{where}/x: knots must increase')
    return x, y


def natural_spline(element: ET.Element, where: str) -> Function:
    """Natural cubic spline through the knots; straight lines with the end slopes outside them."""
    x, y = knots(element, where, 2)
    if x.size == 2:
        return piecewise_linear(element, where)
    spline = CubicSpline(x, y, bc_type='natural')
    slope = spline.derivative()

    def evaluate(q):
        q = np.asarray(q, float)
        inside = np.clip(q, x[0], x[-1])
        return spline(inside) + np.where(q < x[0], (q - x[0]) * slope(x[0]), 0.0) + np.where(
            q > x[-1], (q - x[-1]) * slope(x[-1]), 0.0)
    return evaluate


def piecewise_linear(element: ET.Element, where: str) -> Function:
    x, y = knots(element, where, 2)
    head, tail = (y[1] - y[0]) / (x[1] - x[0]), (y[-1] - y[-2]) / (x[-1] - x[-2])

    def evaluate(q):
        q = np.asarray(q, float)
        return np.interp(q, x, y) + np.where(q < x[0], (q - x[0]) * head, 0.0) + np.where(
            q > x[-1], (q - x[-1]) * tail, 0.0)
    return evaluate


def polynomial(element: ET.Element, where: str) -> Function:
    coefficients = numbers(element.find('coefficients'), f'{where}/coefficients')
    return lambda q: np.polyval(coefficients, q)


def multiplier(element: ET.Element, where: str) -> Function:
    scale = float(numbers(element.find('scale'), f'{where}/scale')[0]) if element.find('scale') is not None else 1.0
    inner = list(element.find('function') if element.find('function') is not None else [])
    require(len(inner) == 1, f'{where}/function: MultiplierFunction needs one function inside')
    wrapped = read_function(inner[0], f'{where}/function')
    return lambda q: scale * wrapped(q)


READERS = {'LinearFunction': linear, 'Constant': constant, 'SimmSpline': natural_spline,
           'NaturalCubicSpline': natural_spline, 'PiecewiseLinearFunction': piecewise_linear,
           'PolynomialFunction': polynomial, 'MultiplierFunction': multiplier}


def read_function(element: ET.Element, where: str) -> Function:
    """The callable of one function element; an unknown kind is refused, naming it."""
    reader = READERS.get(element.tag)
    require(reader is not None, f'{where}: function {element.tag} not supported (supported: {", ".join(READERS)})')
    return reader(element, where)
