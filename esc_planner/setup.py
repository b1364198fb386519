from setuptools import setup

package_name = "esc_planner"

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
    description="PSL frontier selection and the navigation policy; emits Twist commands.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "planner_node = esc_planner:planner_node",
        ],
    },
)
