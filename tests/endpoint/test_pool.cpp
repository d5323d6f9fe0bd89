// One tuning pool for all runs: results do not depend on how many runs share it.
#include <doctest/doctest.h>
#include <signal.h>

#include "server_process.hpp"

using namespace endpoint;

TEST_CASE("results are byte-identical whether a run has the pool alone or shares it") {
  ServerProcess server({"--max-runs", "3", "--tuning-threads", "2"});
  auto client = server.client();
  json config = online_small();
  config["pso"]["particles"] = 8;
  config["trajectory"]["duration"] = 3.0;
  const std::string alone = start_run(*client, config);
  REQUIRE(wait_for_status(*client, alone, {"done"}) == "done");
  const std::string expected = client->Get("/api/runs/" + alone + "/result")->body;
  REQUIRE(!expected.empty());

  std::vector<std::string> shared;
  for (int i = 0; i < 3; ++i) shared.push_back(start_run(*client, config));
  // A different run in between, so that the pool serves unlike jobs at once.
  json other = offline_small();
  other["pso"]["particles"] = 7;
  const std::string different = start_run(*client, other);
  for (const auto& id : shared) {
    CAPTURE(id);
    REQUIRE(wait_for_status(*client, id, {"done"}) == "done");
    CHECK(client->Get("/api/runs/" + id + "/result")->body == expected);
  }
  REQUIRE(wait_for_status(*client, different, {"done"}) == "done");
  CHECK(client->Get("/api/runs/" + different + "/result")->body != expected);
  CHECK(server.stop(SIGTERM, 2s));
}
