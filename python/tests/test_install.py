"""cmake --install: the package imports from the prefix, outside the source tree, with the
command line, configs and robot models it needs."""

import os
import pathlib
import subprocess
import sys
import textwrap

import pytest

BUILD = os.environ.get("TD3SIM_BUILD_DIR")


@pytest.mark.skipif(not BUILD, reason="needs TD3SIM_BUILD_DIR (ctest sets it)")
def test_the_installed_module_works_from_anywhere(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", BUILD, "--prefix", str(prefix)], check=True,
                   capture_output=True)
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    site = prefix / "lib" / version / "dist-packages"
    assert (site / "td3sim" / "__init__.py").exists()
    assert (prefix / "bin" / "td3sim").exists()
    assert (prefix / "share" / "td3sim" / "configs" / "default.yaml").exists()
    assert (prefix / "share" / "td3sim" / "models" / "hopper.xml").exists()
    script = textwrap.dedent("""
        import td3sim, numpy as np
        print(td3sim.__file__)
        print(td3sim.estimate(env="ant", timing_only=True, iterations=5)["fips"] > 0)
        print(td3sim.bfp.quantize(np.array([1.0, 3.0]), 2).tolist())
    """)
    env = dict(os.environ, PYTHONPATH=str(site))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=tmp_path, env=env, check=True)
    lines = done.stdout.split("\n")
    assert pathlib.Path(lines[0]).is_relative_to(site)
    assert lines[1] == "True"
    assert lines[2] == "[1.0, 3.0]"
