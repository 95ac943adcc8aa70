#include "loopsim/loopsim.hpp"

namespace loopsim {

const char* version() { return LOOPSIM_VERSION; }

}  // namespace loopsim
