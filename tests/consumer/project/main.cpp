// Links ilc::design from an installed package and checks one result.
#include <iostream>

#include "ilc/core/errors.h"

int main() {
  const ilc::InputError error({"trial.csv", 3, "t"}, "time not increasing");
  if (std::string(error.what()) != "trial.csv:3: field 't': time not increasing") return 1;
  std::cout << "consumer ok\n";
  return 0;
}
