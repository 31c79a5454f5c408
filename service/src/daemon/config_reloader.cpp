#include "pfsd/daemon/config_reloader.hpp"

#include "pfsd/config/qos_check.hpp"
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {

ConfigReloader::Result reload_config(const std::string& path, const std::atomic<bool>* cancel) {
  ConfigReloader::Result r;
  try {
    DaemonConfig c = daemon_config_from_text(read_config_text(path, kMaxConfigFileBytes, cancel),
                                             path);
    resolve_and_check_qos(c, QosCheck::kWithoutLoading, cancel);
    r.config = std::move(c);
  } catch (const std::exception& e) {  // ConfigError, or anything else a hostile file causes
    r.error = e.what();
  }
  return r;
}

ConfigReloader::ConfigReloader(std::string path)
    : path_(std::move(path)), thread_([this] { loop(); }) {}

ConfigReloader::~ConfigReloader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  wake_.notify_one();
  thread_.join();
}

void ConfigReloader::request() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    requested_ = true;
  }
  wake_.notify_one();
}

std::optional<ConfigReloader::Result> ConfigReloader::take() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (done_.empty()) return std::nullopt;
  Result r = std::move(done_.front());
  done_.pop_front();
  return r;
}

bool ConfigReloader::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return requested_ || reading_;
}

void ConfigReloader::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    wake_.wait(lock, [this] { return requested_ || stop_.load(); });
    if (stop_.load()) return;
    requested_ = false;
    reading_ = true;
    lock.unlock();
    Result r = reload_config(path_, &stop_);  // the mutex is free meanwhile: take() never waits
    lock.lock();
    reading_ = false;
    if (stop_.load()) return;
    done_.push_back(std::move(r));
  }
}

}  // namespace pfsd
