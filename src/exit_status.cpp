#include "src/exit_status.hpp"

#include <stdexcept>

#include "plant/input_error.hpp"
#include "render/gl_context.hpp"
#include "src/run_scenario.hpp"

namespace nmpc {

ErrorReport ReportError(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const InputError& e) {
    return {kExitBadInput, e.what()};  // FILE:LINE:COL: what is wrong
  } catch (const RenderError& e) {
    return {kExitBadInput, std::string("testbench: ") + e.what()};
  } catch (const ToolError& e) {
    return {kExitBadInput, std::string("testbench: error: ") + e.what()};
  } catch (const std::exception& e) {
    return {kExitInternalError, std::string("testbench: internal error: ") + e.what()};
  } catch (...) {
    return {kExitInternalError, "testbench: internal error: an exception of unknown type"};
  }
}

}  // namespace nmpc
