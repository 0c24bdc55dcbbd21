// Fixture: an arrow the table allows (jobs -> core).
#pragma once
#include "core/bad.h"
