# Installs the package into the build tree and builds a tiny project that
# uses find_package(ilc) and links ilc::design.
