"""The run-time BLAS limit: every BLAS library numpy and scipy loaded runs one thread."""

import subprocess
import sys


def test_single_threaded_blas_limits_every_loaded_blas():
    # a fresh interpreter: the test process may already be limited by an earlier test
    code = (
        "from threadpoolctl import threadpool_info\n"
        "import numpy\n"
        "from aim_mav.blas import single_threaded_blas\n"
        "single_threaded_blas()\n"
        "blas = [p for p in threadpool_info() if p['user_api'] == 'blas']\n"
        "assert blas, threadpool_info()\n"
        "print(max(p['num_threads'] for p in blas))\n"
    )
    env = {"PATH": "/usr/bin:/bin", "OPENBLAS_NUM_THREADS": "2"}  # a multi-threaded start
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "1"
