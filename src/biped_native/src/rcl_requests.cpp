// Which services have requests, without a wait set or a take attempt per service: the
// middleware's new-request callback (rcl_service_set_on_new_request_callback, what rclpy's
// EventsExecutor listens with) counts each service's requests into an atomic counter, and
// ``pending`` is one pass over the counters. The executor (biped_ros.executor) then takes
// only from the services that have one. A take attempt costs about 4.7 us a service from
// Python on the slower VM, so polling the container's 49 services cost about 27 us a tick.
//
// The counters are never freed: the middleware may call a service's callback until that
// service is destroyed, which this class does not see (rclpy destroys it), so a counter
// outlives every service that was given it. A watch holds one per service it ever watched:
// a few hundred bytes over a run.
#include <nanobind/nanobind.h>
#include <nanobind/stl/vector.h>

#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include <rcl/error_handling.h>
#include <rcl/service.h>

namespace nb = nanobind;

namespace {

void count_requests(const void *counter, std::size_t requests) {
  static_cast<std::atomic<std::size_t> *>(const_cast<void *>(counter))
      ->fetch_add(requests, std::memory_order_relaxed);
}

class RequestWatch {
 public:
  // Watch exactly these services (rcl_service_t pointers, rclpy's handle ``pointer``), in
  // this order: ``pending`` names them by their index here. The callback is set again on
  // every call, each service keeping its counter: a service at the address of a destroyed
  // one, or one another executor took the callback of, is watched all the same, and the
  // middleware counts the requests already waiting when a callback is set.
  void watch(const std::vector<std::uintptr_t> &services) {
    std::vector<std::atomic<std::size_t> *> counters;
    counters.reserve(services.size());
    for (const std::uintptr_t service : services) {
      auto found = counters_.find(service);
      std::atomic<std::size_t> *counter = found == counters_.end()
          ? new std::atomic<std::size_t>(0)      // never freed: see the top
          : found->second;
      if (found == counters_.end()) counters_.emplace(service, counter);
      if (rcl_service_set_on_new_request_callback(
              reinterpret_cast<const rcl_service_t *>(service), count_requests, counter) !=
          RCL_RET_OK) {
        const std::string why = rcl_get_error_string().str;
        rcl_reset_error();
        throw std::runtime_error("rcl_service_set_on_new_request_callback failed: " + why);
      }
      counters.push_back(counter);
    }
    watched_ = std::move(counters);
  }

  // The indices of the watched services that had a request since the last call (their
  // counts cleared: take every request of each until none is left).
  std::vector<int> pending() {
    std::vector<int> ready;
    for (std::size_t i = 0; i < watched_.size(); ++i) {
      if (watched_[i]->load(std::memory_order_relaxed) != 0 &&
          watched_[i]->exchange(0, std::memory_order_acq_rel) != 0) {
        ready.push_back(static_cast<int>(i));
      }
    }
    return ready;
  }

  std::size_t size() const { return watched_.size(); }

 private:
  std::unordered_map<std::uintptr_t, std::atomic<std::size_t> *> counters_;
  std::vector<std::atomic<std::size_t> *> watched_;
};

}  // namespace

void bind_requests(nb::module_ &m) {
  nb::class_<RequestWatch>(m, "RequestWatch")
      .def(nb::init<>())
      .def("watch", &RequestWatch::watch, nb::arg("service_pointers"),
           "watch these rcl_service_t (rclpy handles' ``pointer``), in order")
      .def("pending", &RequestWatch::pending,
           "indices of the watched services with a request since the last call")
      .def("__len__", &RequestWatch::size);
}
