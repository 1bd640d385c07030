// The studio reaching up into the command line: the rule check must name it.
#include "geometry/mesh.h"
#include "cli/render_command.h"
