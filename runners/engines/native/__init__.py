"""The compiled step loop (issue 12; docs/compiled-loop.md): C kernels of the pair physics
(cradle_kernels.c), the step kernel (cradle_loop.c) and a MuJoCo driver (cradle_mujoco.c)
over one data layout (cradle.h), their ctypes face
(:mod:`.layout`, :mod:`.loader`) and the driver the run loop hands the quiet steps to
(:mod:`.driver`).  Optional: without a compiler at install the Python loop runs."""
