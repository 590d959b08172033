#include "framework/fused_step.hpp"

namespace mosaic {

// Out of line: FusedStage's type information lives once, in the framework
// library, for the container's dynamic_cast of the plug-ins' components.
FusedStage::~FusedStage() = default;
FusedPlant::~FusedPlant() = default;

}  // namespace mosaic
