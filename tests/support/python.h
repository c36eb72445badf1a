// Test support for the optional interoperability tests: a python3 that has the modules a fixture
// script needs (Debian's python3-numpy, -h5py, -torch), and running such a script without a shell.
#pragma once

#include <string>
#include <vector>

#include "core/process.h"

namespace mp::testing {

// The first of python3 on PATH and /usr/bin/python3 that imports `modules` ("numpy, h5py"), or ""
// when neither does: the first python3 on PATH may be another installation without them.
inline std::string python_with(const std::string& modules) {
  for (const char* candidate : {"python3", "/usr/bin/python3"}) {
    if (core::program_succeeds({candidate, "-c", "import " + modules})) return candidate;
  }
  return "";
}

// Exit status of `python script args...`, output inherited (shown by the test runner on failure).
inline int run_python(const std::string& python, const std::string& script,
                      const std::vector<std::string>& args) {
  std::vector<std::string> argv = {python, script};
  argv.insert(argv.end(), args.begin(), args.end());
  return core::run_program(argv);
}

}  // namespace mp::testing
