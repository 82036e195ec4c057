// A design source that includes a robot header: the layering check must refuse it.
#include "ilc/design/lifted.h"
#include "ilc/robot/model.h"
