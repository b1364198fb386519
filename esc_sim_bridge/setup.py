from setuptools import setup

package_name = "esc_sim_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="esc-ros developers",
    maintainer_email="esc-ros@example.org",
    description=(
        "PyBullet bridge standing in for the robot: RGB-D camera, odometry, clock, cmd_vel."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim_bridge_node = esc_sim_bridge:sim_bridge_node",
        ],
    },
)
