import pathlib
import sys

import pytest
import torch as th

sys.path.insert(0, str(pathlib.Path(__file__).parent))


@pytest.fixture(autouse=True)
def one_torch_thread():
    th.set_num_threads(1)
