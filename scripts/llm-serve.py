"""llama-cpp-python's OpenAI-compatible server (`python -m llama_cpp.server ...`) with llama.cpp's
extra buffer types turned off.

On this project's machines the llama.cpp that llama-cpp-python 0.3.38 bundles faults in its AMX
matrix kernels, which it reaches through the "extra" weight buffer types (weight repacking).
`Llama(use_extra_bufts=False)` avoids them, but the server has no setting for it, so this launcher
sets the field on the default model parameters before the server loads the model. Arguments are
the server's own (`--model`, `--host`, `--port`, ...).
"""

import runpy
import sys

import llama_cpp.llama_cpp as lib

_default_params = lib.llama_model_default_params


def _params_without_extra_bufts():
    params = _default_params()
    params.use_extra_bufts = False
    return params


lib.llama_model_default_params = _params_without_extra_bufts
sys.argv[0] = "llama_cpp.server"
runpy.run_module("llama_cpp.server", run_name="__main__", alter_sys=True)
