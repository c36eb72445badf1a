// A test seam of the synth job: a function the workers call before each file, so that tests can
// raise a fault that is not the file's (a failed check, bad_alloc) and see it stop the run.
#pragma once

#include <functional>
#include <string>

namespace mp::data::detail {

// Called with the file's path relative to the AMASS folder; empty (the default) = not called.
// Set it before synthesize_dataset starts and clear it after; the workers only read it.
using SynthFileHook = std::function<void(const std::string& relative)>;
SynthFileHook& synth_file_hook();

}  // namespace mp::data::detail
