from setuptools import setup

package_name = "esc_perception"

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
    description="Open-vocabulary grounding of object and room prompts in RGB frames.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "perception_node = esc_perception:perception_node",
        ],
    },
)
