// What a forked child that reads an untrusted file does first (the mesh import, the HDF5
// probe): a crash there must end that child only, and a child whose parent is gone must not run
// on in a hung library call. Included by those two .cc files only.
#pragma once

#include <signal.h>
#include <sys/prctl.h>

// Declared by the sanitizer runtimes when one is linked (weak: null otherwise).
extern "C" void __sanitizer_set_death_callback(void (*callback)()) __attribute__((weak));

namespace ngdf {

// The host's crash handlers (a fuzzer's, Python's faulthandler, a sanitizer's death callback
// that reports and saves the input) do not run in the child: crash signals take their default
// action, a sanitizer's report ends the child through `on_sanitizer_death` (an _exit with a
// status the parent recognises), and the child dies with its parent (found: hung import
// children ran on for an hour after their parent was killed).
inline void IsolateForkedChild(void (*on_sanitizer_death)()) {
  for (const int signal : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::signal(signal, SIG_DFL);
  if (&__sanitizer_set_death_callback != nullptr) __sanitizer_set_death_callback(on_sanitizer_death);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
}

}  // namespace ngdf
