// pfsd: the PFS map daemon. Placeholder until the daemon issue lands.
#include <iostream>

int main() {
  std::cout << "pfsd " << PFS_VERSION << '\n';
  return 0;
}
