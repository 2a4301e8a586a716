// The live web view for real: `updraft live --web` and `updraft web` serve the page, a
// headless Chromium driven by Selenium (tests/web/web_check.py) loads it and watches pushed
// snapshots: gliders that move, the thermal's truth, a time series, a sweep's progress.
// Plain HTTP checks go through curl. Everything runs inside a network namespace of the
// test's own, so the view's port and DDS traffic stay in it. Screenshots are kept in
// <build>/test-artifacts.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <thread>
#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include "experiment/config.h"
#include "support/netns.h"
#include "support/paths.h"
#include "support/subprocess.h"

using namespace std::chrono_literals;
using updraft::test::NetnsCluster;
using updraft::test::read_file;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::TempDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

using updraft::test::kBin;
using updraft::test::kQuick;
const std::string kCheck = UPDRAFT_SOURCE_DIR "/tests/web/web_check.py";

class Web : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    if (!NetnsCluster::available(&why)) GTEST_SKIP() << why;
    if (!fs::exists("/usr/bin/chromium") || !fs::exists("/usr/bin/chromedriver")) {
      GTEST_SKIP() << "no chromium / chromium-driver (scripts/setup installs them)";
    }
    cluster_ = std::make_unique<NetnsCluster>("uw" + std::to_string(getpid() % 100000), 1, 75, true);
    fs::create_directories(artifacts_);
  }
  void TearDown() override {
    for (auto& p : procs_) p->signal(SIGTERM);
    for (auto& p : procs_) {
      if (p->wait(20s) < 0) p->signal(SIGKILL);
    }
    procs_.clear();
    cluster_.reset();
  }
  Subprocess& start(std::vector<std::string> argv) {
    procs_.push_back(std::make_unique<Subprocess>(cluster_->in(0, std::move(argv))));
    return *procs_.back();
  }
  /// Runs the browser check inside the namespace; returns what it saw.
  nlohmann::json browse(const std::string& url, const std::string& screenshot, std::vector<std::string> checks) {
    std::vector<std::string> argv{"/usr/bin/python3", kCheck, url, artifacts_ + "/" + screenshot};
    argv.insert(argv.end(), checks.begin(), checks.end());
    std::string out, err;
    const int rc = run_command(cluster_->in(0, argv), &out, &err, 120s);
    EXPECT_EQ(rc, 0) << err << out;
    EXPECT_GT(fs::file_size(artifacts_ + "/" + screenshot), 10000u);  // a page was drawn
    return rc == 0 ? nlohmann::json::parse(out) : nlohmann::json::object();
  }
  /// HTTP status of a request made from inside the namespace (0: no connection).
  int http_status(const std::string& url, const std::string& method = "GET", std::string* body = nullptr) {
    std::string out, err;
    std::vector<std::string> curl{"curl", "-s", "-X", method, "-o", tmp_.path() + "/body", "-w", "%{http_code}",
                                  "--max-time", "10", url};
    if (method != "GET") curl.insert(curl.end(), {"--data", "x"});
    run_command(cluster_->in(0, curl), &out, &err, 30s);
    if (body) *body = fs::exists(tmp_.path() + "/body") ? read_file(tmp_.path() + "/body") : "";
    return out.empty() ? 0 : std::stoi(out);
  }
  /// Until the page's snapshot API answers with a snapshot `pred` accepts (polled from inside
  /// the namespace), or the timeout.
  bool wait_snapshot(int port, const std::function<bool(const nlohmann::json&)>& pred, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/api/snapshot";
    while (std::chrono::steady_clock::now() < deadline) {
      std::string body;
      if (http_status(url, "GET", &body) == 200) {
        const auto snapshot = nlohmann::json::parse(body, nullptr, false);
        if (!snapshot.is_discarded() && pred(snapshot)) return true;
      }
      std::this_thread::sleep_for(100ms);
    }
    return false;
  }
  std::string quick_model() {
    std::string err;
    EXPECT_EQ(run_command({kBin + "/updraft", "sweep", "--in-process", kQuick, "--out", tmp_.path() + "/q", "--no-plots"},
                          nullptr, &err),
              0)
        << err;
    return tmp_.path() + "/q/model.pb";
  }

  TempDir tmp_;
  const std::string artifacts_ = std::string(UPDRAFT_BIN_DIR) + "/../test-artifacts";
  std::unique_ptr<NetnsCluster> cluster_;
  std::vector<std::unique_ptr<Subprocess>> procs_;
};

TEST_F(Web, ABrowserWatchesGlidersFlyThroughTheThermal) {
  // GIVEN `updraft live` flying three gliders at 10 x real time, with its web view on
  const std::string model = quick_model();
  Subprocess& live = start({kBin + "/updraft", "live", kQuick, "--method", "neuron", "--model", model, "--gliders", "3", "--real-time-factor",
                            "10", "--web", "18080", "--out", tmp_.path() + "/live", "--domain", "11", "--no-plots"});
  ASSERT_TRUE(wait_snapshot(18080, [](const auto& snap) { return snap.contains("aircraft") && snap["aircraft"].size() == 3; },
                            60s))
      << live.stderr_text();
  // WHEN a browser opens it
  const auto seen = browse("http://127.0.0.1:18080/", "web-live.png", {"--aircraft", "3", "--thermals"});
  // THEN it shows the three gliders moving, the thermal, and a time series
  EXPECT_EQ(seen.value("aircraft", 0), 3) << seen.dump();
  EXPECT_EQ(seen.value("moved", nlohmann::json::array()).size(), 3u) << seen.dump();
  EXPECT_EQ(seen.value("thermals", 0), 1) << seen.dump();
  EXPECT_GE(seen.value("series_points", 0), 2) << seen.dump();
  EXPECT_GE(seen.value("updates", 0), 2) << seen.dump();
  // ... the snapshot API says the same in JSON, at the thermal the experiment places
  std::string body;
  ASSERT_EQ(http_status("http://127.0.0.1:18080/api/snapshot", "GET", &body), 200);
  const auto snapshot = nlohmann::json::parse(body);
  ASSERT_EQ(snapshot["aircraft"].size(), 3u);
  EXPECT_EQ(snapshot["aircraft"][1]["id"], "g2");
  EXPECT_DOUBLE_EQ(snapshot["aircraft"][1]["y_m"].get<double>(), 50.0);  // glider_spacing_m
  ASSERT_EQ(snapshot["thermals"]["list"].size(), 1u);
  EXPECT_DOUBLE_EQ(snapshot["thermals"]["list"][0]["x_m"].get<double>(), 800.0);
  // ... and what the page does not serve is refused, with the reason
  EXPECT_EQ(http_status("http://127.0.0.1:18080/no-such-page", "GET", &body), 404);
  EXPECT_THAT(body, HasSubstr("no /no-such-page here"));
  EXPECT_EQ(http_status("http://127.0.0.1:18080/api/snapshot", "POST", &body), 405);
  // ... and it listens on localhost only: the namespace's own address is refused
  EXPECT_EQ(http_status("http://" + cluster_->ip(0) + ":18080/api/snapshot"), 0);
  ASSERT_EQ(live.wait(120s), 0) << live.stderr_text();
  EXPECT_THAT(live.stderr_text(), HasSubstr("live run scored"));
}

TEST_F(Web, ShowsTheProgressOfASweepRunningBesideIt) {
  // GIVEN `updraft web` on a domain, and a browser showing it
  Subprocess& web = start({kBin + "/updraft", "web", "--port", "18081", "--domain", "12"});
  ASSERT_TRUE(wait_snapshot(18081, [](const auto&) { return true; }, 30s)) << web.stderr_text();
  Subprocess& browser =
      start({"/usr/bin/python3", kCheck, "http://127.0.0.1:18081/", artifacts_ + "/web-sweep.png", "--sweep"});
  ASSERT_TRUE(browser.wait_for_stderr([](const std::string& e) { return e.find("the page is live") != std::string::npos; },
                                      60s))
      << browser.stderr_text();
  // WHEN the paper's sweep runs there with two workers
  const std::string paper = UPDRAFT_SOURCE_DIR "/deploy/experiments/paper.textproto";
  const auto total = updraft::experiment::load_experiment(paper).total_runs();
  Subprocess& run = start({kBin + "/updraft", "run", paper, "--workers", "2", "--out", tmp_.path() + "/paper", "--domain",
                           "12", "--no-plots"});
  ASSERT_EQ(run.wait(300s), 0) << run.stderr_text();
  // THEN the browser showed its progress while it ran, and then its end
  ASSERT_EQ(browser.wait(120s), 0) << browser.stderr_text();
  const auto seen = nlohmann::json::parse(browser.stdout_text());
  const auto lines = seen.value("sweep", std::vector<std::string>());
  ASSERT_GE(lines.size(), 2u) << seen.dump();
  EXPECT_THAT(lines.front(), ::testing::ContainsRegex(fmt::format("^[0-9]+ / {} runs", total))) << seen.dump();
  EXPECT_THAT(lines.front(), ::testing::Not(HasSubstr("complete"))) << seen.dump();
  EXPECT_THAT(lines.back(), ::testing::StartsWith(fmt::format("{} / {} runs", total, total))) << seen.dump();
  EXPECT_THAT(lines.back(), HasSubstr("(complete)"));
  // ... and the snapshot API has the whole sweep and the two workers that ran it
  std::string body;
  ASSERT_EQ(http_status("http://127.0.0.1:18081/api/snapshot", "GET", &body), 200);
  const auto snapshot = nlohmann::json::parse(body);
  EXPECT_EQ(snapshot["sweep"]["runs_done"], total) << body;
  EXPECT_TRUE(snapshot["sweep"]["complete"].get<bool>()) << body;
  int workers = 0;
  for (const auto& s : snapshot["services"]) workers += s.value("role", "") == "worker" ? 1 : 0;
  EXPECT_EQ(workers, 2) << body;
}

}  // namespace
