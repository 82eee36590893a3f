"""colcon builds the three ament_python packages of ros_ws/ into a ROS 2 install space.

``ros2 run <pkg> <exe>`` finds a package through
``<prefix>/share/ament_index/resource_index/packages/<pkg>`` in an AMENT_PREFIX_PATH entry and
runs ``<prefix>/lib/<pkg>/<exe>``, so the build must put the marker, ``package.xml`` and the
console scripts there. Build, install and log spaces go to a temporary directory, and
COLCON_HOME points there too so a developer's colcon defaults do not change the build.
"""
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ("catenary_sim", "vehicle_track_sim", "contact_coupler")


def test_colcon_build_installs_ament_layout(tmp_path):
    colcon = Path(sys.executable).with_name("colcon")
    install = tmp_path / "install"
    result = subprocess.run(
        [
            str(colcon), "--log-base", str(tmp_path / "log"), "build",
            "--base-paths", str(REPO / "ros_ws" / "src"),
            "--build-base", str(tmp_path / "build"),
            "--install-base", str(install),
        ],
        cwd=tmp_path, env=dict(os.environ, COLCON_HOME=str(tmp_path / "colcon_home")),
        capture_output=True, text=True, timeout=600,
    )
    assert result.returncode == 0, result.stdout + result.stderr

    for pkg in PACKAGES:
        prefix = install / pkg
        assert (prefix / "share/ament_index/resource_index/packages" / pkg).is_file()
        installed_xml = prefix / "share" / pkg / "package.xml"
        assert installed_xml.read_bytes() == (REPO / "src" / pkg / "package.xml").read_bytes()

    railcat = install / "contact_coupler/lib/contact_coupler/railcat"
    assert railcat.is_file() and os.access(railcat, os.X_OK)
    # the example of the open pantograph interface: ros2 run vehicle_track_sim
    # active_pantograph_node (run by tests/integration/test_pantograph_interface.py)
    example = install / "vehicle_track_sim/lib/vehicle_track_sim/active_pantograph_node"
    assert example.is_file() and os.access(example, os.X_OK)

    _installed_graph_runs(install, tmp_path)


EXECUTABLES = {"catenary_sim": "catenary_node", "vehicle_track_sim": "vehicle_track_node",
               "contact_coupler": "coupler_node"}


def _installed_graph_runs(install: Path, tmp_path: Path) -> None:
    """What ``ros2 run <pkg> <exe>`` would start: the package found through the ament index
    (AMENT_PREFIX_PATH as the install space's setup script sets it), the executable at
    ``<prefix>/lib/<pkg>/<exe>``; the three, started so, run the short line to the end."""
    env = dict(os.environ, AMENT_PREFIX_PATH=os.pathsep.join(str(install / p) for p in PACKAGES),
               ROS_DOMAIN_ID=str(200 + os.getpid() % 30),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    lookup = subprocess.run(
        [sys.executable, "-c", "import sys; from ament_index_python.packages import "
         "get_package_prefix as p; print('\\n'.join(p(n) for n in sys.argv[1:]))",
         *EXECUTABLES], env=env, capture_output=True, text=True, timeout=60)
    assert lookup.returncode == 0, lookup.stderr
    prefixes = dict(zip(EXECUTABLES, lookup.stdout.split()))
    params = REPO / "ros_ws" / "params" / "railcat.yaml"
    short_line = REPO / "tests" / "data" / "short-line.yaml"
    procs = {}
    for pkg, exe in EXECUTABLES.items():
        path = Path(prefixes[pkg]) / "lib" / pkg / exe
        assert path == install / pkg / "lib" / pkg / exe
        assert path.is_file() and os.access(path, os.X_OK), path
        procs[pkg] = subprocess.Popen(
            [str(path), "--ros-args", "--params-file", str(params),
             # node-specific rules: the file's coupler section would win over plain -p
             "-p", f"{exe.removesuffix('_node')}:scenario:={short_line}",
             "-p", f"coupler:out:={tmp_path / 'out'}", "-p", "coupler:quiet:=true"],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        try:
            out, err = procs["contact_coupler"].communicate(timeout=300)
        except subprocess.TimeoutExpired:
            for p in procs.values():
                p.kill()
            raise AssertionError("the installed graph did not finish: " + " | ".join(
                p.communicate()[1] for p in procs.values()))
        assert procs["contact_coupler"].returncode == 0, out + err
        for pkg in ("catenary_sim", "vehicle_track_sim"):
            _, perr = procs[pkg].communicate(timeout=30)
            assert procs[pkg].returncode == 0, perr
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.communicate()
    stats = (tmp_path / "out" / "stats.json").read_text()
    assert '"failure": null' in stats
