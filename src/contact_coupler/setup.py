"""setuptools build of the contact_coupler ament_python package.

The resource marker and package.xml go where ament_index and ``ros2 run`` look for them;
setup.cfg sends console scripts to lib/contact_coupler.
"""
from setuptools import find_packages, setup

package_name = 'contact_coupler'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['scenarios/*.yaml', 'studies/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    maintainer='railcat maintainers',
    maintainer_email='maintainers@railcat.invalid',
    description='Pantograph-catenary contact, iterative coupling loop, recording and the railcat CLI.',
    license='Apache-2.0',
    python_requires='>=3.11',
    entry_points={
        'console_scripts': [
            'railcat = contact_coupler.cli:main',
            'coupler_node = contact_coupler.graph.coupler:main',
        ],
    },
)
