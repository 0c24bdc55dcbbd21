// Fixture: an arrow against the table (core -> jobs).
#pragma once
#include "jobs/cli.h"
