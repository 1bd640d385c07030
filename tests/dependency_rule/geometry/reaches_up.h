// A geometry header that reaches up into the studio: the rule check must name it.
#pragma once
#include "ui/studio.h"
