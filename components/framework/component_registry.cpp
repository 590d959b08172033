#include "component.hpp"

namespace mosaic {

std::map<std::string, ComponentFactory>& component_registry() {
  static std::map<std::string, ComponentFactory> r;
  return r;
}

}  // namespace mosaic
