"""ament_python package of the physics core; also a plain pip-installable distribution."""
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = 'knee_wear_core'
HERE = Path(__file__).parent


def _package_data():
    """Ship the real data (meshes, gait, loads) with their NOTICE files inside the package."""
    root = HERE / PACKAGE
    return [str(p.relative_to(root)) for p in (root / 'data').rglob('*') if p.is_file()]


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={PACKAGE: _package_data()},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools', 'numpy', 'trimesh', 'embreex', 'xxhash', 'scipy', 'mcap', 'pyyaml', 'matplotlib'],
    zip_safe=False,
    maintainer='knee-sim developers',
    maintainer_email='dev@knee-sim.invalid',
    description='Elastic-foundation contact and wear of knee surfaces (no ROS).',
    license='Apache-2.0',
    python_requires='>=3.10',
)
