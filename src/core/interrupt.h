// Ctrl-C handling: the CLI installs a SIGINT handler that only sets a flag; long loops call
// throw_if_interrupted() so outputs are cleaned up (or kept for --resume) by destructors, and
// main() exits 130.
#pragma once

namespace mp::core {

void install_interrupt_handler();
bool interrupted();
// Throws mp::Error("interrupted") if Ctrl-C was pressed.
void throw_if_interrupted();

}  // namespace mp::core
