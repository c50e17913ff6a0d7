// The OpenMP wait policy of a CPU-bound tool process.
//
// libtorch's kernels run on GNU OpenMP, whose idle workers spin for a while after each
// parallel region before they sleep. On a 2-core machine the spinning worker takes the
// core that a batch-loading thread, or the main thread's serial work between kernels,
// needs: training ran 101–110 images/s with the default policy against 126–128 with
// OMP_WAIT_POLICY=PASSIVE (same seed, same batches, identical loss), and an evaluation
// took 12.2 s against 9.8 s. libgomp reads the variable once, when it is loaded, before
// main() runs, so the only way to change it for this process is to start it again.
#pragma once

namespace radarplace {

// When OMP_WAIT_POLICY is unset, sets it to PASSIVE and replaces this process with
// `executable` run on `argv` (normally "/proc/self/exe" and main's argv), so the new
// image starts with the policy in effect. A value the user set is left alone and the
// call returns; so does a failed exec (the process goes on with the default policy).
// Call it first thing in main(), before any thread starts.
void RestartWithPassiveOpenMpWait(const char* executable, char** argv);

}  // namespace radarplace
