// v2v.interfaces: names or addresses resolved against the host's interfaces, and an interface
// the host does not have refused at load with the list of those it has (issue: V2V on the link
// it is meant for).
#include "pfsd/dds/interfaces.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {
namespace {

const std::vector<dds::HostInterface> kHost = {
    {"lo", "127.0.0.1"}, {"eth0", "10.0.0.2"}, {"v2x0", "192.168.7.4"}, {"v2x0", "192.168.8.4"}};

TEST(Interfaces, NamesAndAddressesResolveToTheAddressesInOrderWithoutRepeats) {
  EXPECT_EQ(dds::resolve_interfaces({"v2x0"}, kHost),
            (std::vector<std::string>{"192.168.7.4", "192.168.8.4"}));
  EXPECT_EQ(dds::resolve_interfaces({"10.0.0.2", "eth0", "lo"}, kHost),
            (std::vector<std::string>{"10.0.0.2", "127.0.0.1"}));
  EXPECT_TRUE(dds::resolve_interfaces({}, kHost).empty());
}

TEST(Interfaces, OneTheHostDoesNotHaveIsAnErrorListingTheInterfacesThereAre) {
  try {
    dds::resolve_interfaces({"eth0", "wlan9"}, kHost);
    FAIL() << "wlan9 accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'wlan9'"), std::string::npos) << what;
    EXPECT_NE(what.find("eth0 (10.0.0.2)"), std::string::npos) << what;
    EXPECT_NE(what.find("v2x0 (192.168.7.4)"), std::string::npos) << what;
  }
  EXPECT_THROW(dds::resolve_interfaces({"10.0.0.3"}, kHost), std::invalid_argument);
}

TEST(Interfaces, ListsSplitOnCommasAndSpaces) {
  EXPECT_EQ(dds::split_list(" v2x0, eth1 ,,wlan0 "),
            (std::vector<std::string>{"v2x0", "eth1", "wlan0"}));
  EXPECT_TRUE(dds::split_list("").empty());
}

TEST(Interfaces, ThisHostHasItsLoopbackInterface) {
  bool lo = false;
  for (const auto& h : dds::host_interfaces()) lo = lo || h.address == "127.0.0.1";
  EXPECT_TRUE(lo);
}

std::string write_config(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(Interfaces, TheConfigurationResolvesV2vInterfacesAtLoad) {
  const std::string ok = write_config("pfsd-ifaces-ok.yaml", "v2v:\n  interfaces: lo\n");
  EXPECT_EQ(load_daemon_config(ok).v2v.interface_addresses, std::vector<std::string>{"127.0.0.1"});
  const std::string none = write_config("pfsd-ifaces-none.yaml", "v2v:\n  enabled: true\n");
  EXPECT_TRUE(load_daemon_config(none).v2v.interface_addresses.empty());  // every interface
  const std::string bad = write_config("pfsd-ifaces-bad.yaml", "v2v:\n  interfaces: nosuch0\n");
  try {
    load_daemon_config(bad);
    FAIL() << "an interface this host does not have was accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("nosuch0"), std::string::npos) << what;
    EXPECT_NE(what.find("lo (127.0.0.1)"), std::string::npos) << what;
  }
  for (const auto& p : {ok, none, bad}) std::filesystem::remove(p);
}

}  // namespace
}  // namespace pfsd
