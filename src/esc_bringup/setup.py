from glob import glob

from setuptools import setup

package_name = "esc_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/params", glob("params/*.yaml")),
        ("share/" + package_name + "/config", glob("config/*")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="esc-ros developers",
    maintainer_email="esc-ros@example.org",
    description="Parameter files, the FastDDS profile and the node graph of esc-ros.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "graph_node = esc_bringup:graph_node",
            "lifecycle_manager = esc_bringup:lifecycle_manager",
        ],
    },
)
