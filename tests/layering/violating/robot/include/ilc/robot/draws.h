// A robot header that draws and includes the command line: refused twice.
#include "ilc/plot/plot.h"
#include "commands.h"
