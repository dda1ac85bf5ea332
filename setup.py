"""ament_python packaging: console scripts land in lib/vib_smoother_ros for `ros2 run`."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'vib_smoother_ros'

setup(
    name=PACKAGE,
    version='0.2.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml') + glob('config/*.xml')),
        (f'share/{PACKAGE}/launch', glob('launch/*.launch.py')),
        (f'share/{PACKAGE}/urdf', glob('urdf/*.urdf')),
        (f'share/{PACKAGE}/foxglove', glob('foxglove/*.json')),
    ],
    install_requires=['setuptools', 'numpy', 'scipy', 'matplotlib', 'pyyaml', 'rosbags', 'tqdm',
                      'numba'],
    extras_require={'view': ['foxglove-sdk'], 'sweep': ['dask[distributed]'],
                    'test': ['pytest', 'pytest-xdist', 'hypothesis', 'websockets', 'mcap',
                             'mcap-ros2-support']},
    zip_safe=True,
    maintainer='vib_smoother_ros maintainers',
    maintainer_email='maintainers@vib-smoother.invalid',
    description='Swing-free velocity command smoothing for cranes and flexible systems.',
    license='Apache-2.0',
    python_requires='>=3.11',
    entry_points={
        'console_scripts': [
            'vib-smoother = vib_smoother_ros.cli:run',
            'smoother_node = vib_smoother_ros.nodes:smoother',
            'plant_node = vib_smoother_ros.nodes:plant',
        ],
    },
)
