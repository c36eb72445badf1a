// three.js ships only ES modules (build/three.core.js and build/three.module.js, which imports
// it), and file:// pages cannot load module files; this joins the two into one classic script.
#pragma once

#include <string>

namespace mp::view::detail {

// One classic script that defines window.THREE with every export of three.module.js (its own and
// those it re-exports from three.core.js). The two sources must have three's build layout: one
// `import {…} from './three.core.js'`, one `export {…} from './three.core.js'` and one final
// `export {…};` in the module, one final `export {…};` in the core. kInternal naming the file
// when the layout differs (a three.js version whose build this code does not know).
std::string three_classic_script(const std::string& core_source, const std::string& module_source);

}  // namespace mp::view::detail
