// The server's HTTP-independent parts: the job queue (bounded, cancel, eviction, progress,
// failures) driven by fake runners, and request validation (locations of timeline errors,
// generation options). No sockets, no model.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "server/job_queue.h"
#include "server/request_validation.h"
#include "stmc/error.h"

using namespace stmc;
using namespace stmc::server;
using Json = nlohmann::json;

namespace {

// A gate the fake runner waits at, so tests decide when the running job may finish.
class Gate {
 public:
  void open() {
    std::lock_guard<std::mutex> l(mu_);
    open_ = true;
    cv_.notify_all();
  }
  // Waits until open, or until `cancel` is set (then throws as the engine does).
  void wait(const GenerateOptions& o) {
    std::unique_lock<std::mutex> l(mu_);
    while (!open_) {
      if (o.cancel && o.cancel->load()) throw Error(ErrorCode::kCancelled, "cancelled");
      cv_.wait_for(l, std::chrono::milliseconds(2));
    }
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool open_ = false;
};

Motion fake_motion(int frames) {
  Motion m;
  m.n_frames = frames;
  m.fps = 20;
  return m;
}

// A model of T diffusion steps whose default sampler is `sampler`.
GenerationLimits limits_of(int T, SamplerKind sampler = SamplerKind::kDdpm) {
  GenerationLimits l;
  l.timesteps = T;
  l.default_sampler = sampler;
  l.default_switch_t = T / 2;
  return l;
}

JobRequest request_named(const std::string& name) {
  JobRequest r;
  r.timeline.name = name;
  r.total_steps = 10;
  return r;
}

// Polls until the job reaches `status` (the worker is another thread); fails after 10 s.
JobSnapshot wait_for(const JobQueue& q, const std::string& id, JobStatus status) {
  for (int i = 0; i < 5000; ++i) {
    const auto s = q.find(id);
    if (s && s->status == status) return *s;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ADD_FAILURE() << "job " << id << " never became " << job_status_name(status);
  return {};
}

void wait_running(const JobQueue& q) {
  for (int i = 0; i < 5000 && q.counts().running == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_EQ(q.counts().running, 1);
}

}  // namespace

TEST(ServerJobQueue, RunsJobsInOrderAndRejectsWhenFull) {
  Gate gate;
  std::mutex mu;
  std::vector<std::string> ran;
  JobQueue q(
      [&](const JobRequest& r, const GenerateOptions& o, std::vector<std::string>& notes) {
        gate.wait(o);
        std::lock_guard<std::mutex> l(mu);
        ran.push_back(r.timeline.name);
        notes.push_back("ran " + r.timeline.name);
        return fake_motion(7);
      },
      JobQueueLimits{2, 32});
  const auto a = q.submit(request_named("a"));
  ASSERT_TRUE(a);
  wait_running(q);  // "a" runs; the queue holds up to 2 more
  const auto b = q.submit(request_named("b"));
  const auto c = q.submit(request_named("c"));
  ASSERT_TRUE(b && c);
  EXPECT_NE(*a, *b);
  EXPECT_NE(*b, *c);
  EXPECT_FALSE(q.submit(request_named("d"))) << "a full queue must refuse";
  const JobQueueCounts counts = q.counts();
  EXPECT_EQ(counts.pending, 2);
  EXPECT_EQ(counts.running, 1);
  EXPECT_EQ(counts.capacity, 2);
  EXPECT_EQ(q.find(*b)->status, JobStatus::kQueued);
  EXPECT_EQ(q.find(*b)->total, 10);  // known before it runs
  gate.open();
  const JobSnapshot sc = wait_for(q, *c, JobStatus::kDone);
  EXPECT_EQ(wait_for(q, *a, JobStatus::kDone).motion->n_frames, 7);
  ASSERT_TRUE(sc.motion);
  ASSERT_EQ(sc.notes.size(), 1u);
  EXPECT_EQ(sc.notes[0], "ran c");
  std::lock_guard<std::mutex> l(mu);
  EXPECT_EQ(ran, (std::vector<std::string>{"a", "b", "c"}));
}

TEST(ServerJobQueue, CancelledQueuedJobNeverRuns) {
  Gate gate;
  std::atomic<int> runs{0};
  JobQueue q(
      [&](const JobRequest&, const GenerateOptions& o, std::vector<std::string>&) {
        ++runs;
        gate.wait(o);
        return fake_motion(1);
      },
      JobQueueLimits{4, 32});
  const auto a = q.submit(request_named("a"));
  wait_running(q);
  const auto b = q.submit(request_named("b"));
  const auto cancelled = q.cancel(*b);
  ASSERT_TRUE(cancelled);
  EXPECT_EQ(cancelled->status, JobStatus::kCancelled);
  EXPECT_EQ(q.counts().pending, 0);
  gate.open();
  wait_for(q, *a, JobStatus::kDone);
  const auto c = q.submit(request_named("c"));  // the worker goes on after a cancelled job
  wait_for(q, *c, JobStatus::kDone);
  EXPECT_EQ(runs.load(), 2) << "the cancelled job must not run";
  EXPECT_EQ(q.find(*b)->status, JobStatus::kCancelled);
  EXPECT_FALSE(q.find(*b)->motion);
  // Cancelling a finished job changes nothing; an unknown id is not found.
  EXPECT_EQ(q.cancel(*a)->status, JobStatus::kDone);
  EXPECT_FALSE(q.cancel("0000000000000000"));
}

TEST(ServerJobQueue, CancelRunningJobAndProgress) {
  JobQueue q(
      [&](const JobRequest&, const GenerateOptions& o, std::vector<std::string>&) {
        o.progress(3, 10);
        for (;;) {  // as the sampler: checks the flag once per step
          if (o.cancel->load()) throw Error(ErrorCode::kCancelled, "cancelled");
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        return fake_motion(1);
      },
      JobQueueLimits{1, 32});
  const auto a = q.submit(request_named("a"));
  wait_running(q);
  JobSnapshot s;
  for (int i = 0; i < 5000; ++i) {
    s = *q.find(*a);
    if (s.step == 3) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(s.status, JobStatus::kRunning);
  EXPECT_EQ(s.step, 3);
  EXPECT_EQ(s.total, 10);
  EXPECT_EQ(q.cancel(*a)->status, JobStatus::kRunning);  // asked; stops at its next step
  wait_for(q, *a, JobStatus::kCancelled);
  EXPECT_EQ(q.counts().running, 0);
}

TEST(ServerJobQueue, FailuresBecomeTheJobsError) {
  JobQueue q(
      [&](const JobRequest& r, const GenerateOptions&, std::vector<std::string>&) -> Motion {
        if (r.timeline.name == "bad") throw_invalid("text 'xyz' is not in the model's table");
        throw std::runtime_error("boom");
      },
      JobQueueLimits{4, 32});
  const auto a = q.submit(request_named("bad"));
  const auto b = q.submit(request_named("other"));
  EXPECT_EQ(wait_for(q, *a, JobStatus::kFailed).error, "text 'xyz' is not in the model's table");
  EXPECT_EQ(wait_for(q, *b, JobStatus::kFailed).error, "internal error: boom");
}

TEST(ServerJobQueue, EvictsOldestFinishedJobs) {
  JobQueue q([](const JobRequest&, const GenerateOptions&,
                std::vector<std::string>&) { return fake_motion(2); },
             JobQueueLimits{8, 2});
  std::vector<std::string> ids;
  for (const char* n : {"a", "b", "c"}) {
    ids.push_back(*q.submit(request_named(n)));
    wait_for(q, ids.back(), JobStatus::kDone);
  }
  EXPECT_FALSE(q.find(ids[0])) << "the oldest finished job is evicted";
  EXPECT_TRUE(q.find(ids[1]));
  EXPECT_TRUE(q.find(ids[2]));
  EXPECT_EQ(q.counts().finished, 2);
}

TEST(ServerJobQueue, ShutdownCancelsQueuedAndStopsRunning) {
  std::atomic<int> runs{0};
  auto q = std::make_unique<JobQueue>(
      [&](const JobRequest&, const GenerateOptions& o, std::vector<std::string>&) -> Motion {
        ++runs;
        while (!o.cancel->load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        throw Error(ErrorCode::kCancelled, "cancelled");
      },
      JobQueueLimits{4, 32});
  const auto a = q->submit(request_named("a"));
  wait_running(*q);
  const auto b = q->submit(request_named("b"));
  q->shutdown();
  EXPECT_EQ(q->find(*a)->status, JobStatus::kCancelled);
  EXPECT_EQ(q->find(*b)->status, JobStatus::kCancelled);
  EXPECT_FALSE(q->submit(request_named("c"))) << "no new jobs after shutdown";
  EXPECT_EQ(runs.load(), 1);
  EXPECT_THROW(JobQueue([](const JobRequest&, const GenerateOptions&,
                           std::vector<std::string>&) { return fake_motion(1); },
                        JobQueueLimits{0, 1}),
               Error);
}

TEST(ServerValidation, LocatesJsonPathsLinesAndFields) {
  FieldError e = locate_error(
      "timeline: tracks[1].intervals[0].end: end must be a number of seconds, not a string");
  EXPECT_EQ(e.track, 1);
  EXPECT_EQ(e.interval, 0);
  EXPECT_EQ(e.field, "end");
  e = locate_error("timeline: tracks[2].intervals[3].bodyparts[1]: body part \"Legs\" is unknown");
  EXPECT_EQ(e.track, 2);
  EXPECT_EQ(e.interval, 3);
  EXPECT_EQ(e.field, "bodyparts");
  // validate_timeline's wording: the field comes from the words, not from a quoted text.
  e = locate_error("timeline: tracks[0].intervals[1]: start 5.0 s is after end 3.0 s");
  EXPECT_EQ(e.interval, 1);
  EXPECT_EQ(e.field, "start");
  e = locate_error("timeline: tracks[0].intervals[2]: \"bend the end\" the text is 1200 bytes");
  EXPECT_EQ(e.field, "text");
  e = locate_error("timeline.txt:3: body part \"Left Arm\" is unknown");
  EXPECT_EQ(e.line, 3);
  EXPECT_EQ(e.track, -1);
  EXPECT_EQ(e.field, "bodyparts");
  e = locate_error("timeline: timeline 0: the timeline spans 700.0 s");
  EXPECT_EQ(e.track, -1);
  EXPECT_EQ(e.line, 0);
}

TEST(ServerValidation, TimelineErrorsNameIntervalAndField) {
  // Syntax (the JSON reader) ...
  const Json bad_type = Json::parse(R"({"tracks":[{"intervals":[{"text":"walk","start":0,"end":3}]},
      {"intervals":[{"text":"wave","start":1,"end":"2"}]}]})");
  try {
    parse_one_timeline(bad_type, "timeline");
    FAIL() << "a string end must be rejected";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].track, 1);
    EXPECT_EQ(e.errors()[0].interval, 0);
    EXPECT_EQ(e.errors()[0].field, "end");
  }
  // ... and semantics (validate_timeline, the plan builder).
  const Json swapped = Json::parse(R"({"tracks":[{"intervals":[
      {"text":"walk","start":0,"end":3,"bodyparts":["legs"]},
      {"text":"sit","start":5,"end":3,"bodyparts":["legs"]}]}]})");
  const Timeline tl = parse_one_timeline(swapped, "timeline");
  try {
    plan_for_options(tl, GenerateOptions(), false);
    FAIL() << "start > end must be rejected";
  } catch (const ApiError& e) {
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].track, 0);
    EXPECT_EQ(e.errors()[0].interval, 1);
    EXPECT_EQ(e.errors()[0].field, "start");
  }
  // Text-format timelines are accepted as a string and located by line.
  try {
    parse_one_timeline(Json("walk # 0 # 3 # legs\nwave # 1 # x # right arm\n"), "timeline");
    FAIL();
  } catch (const ApiError& e) {
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].line, 2);
  }
  EXPECT_THROW(parse_one_timeline(Json(3), "timeline"), ApiError);
  EXPECT_THROW(
      parse_one_timeline(Json::parse(R"({"timelines":[{"tracks":[]},{"tracks":[]}]})"), "timeline"),
      ApiError);
}

TEST(ServerValidation, IntervalRefOfTextTimelines) {
  Timeline tl = parse_one_timeline(
      Json("a # 0 # 4 # legs\nb # 1 # 2 # left arm\nc # 4 # 6 # legs\n"), "timeline");
  // Greedy tracks: a and c on track 0, b on track 1.
  EXPECT_EQ(interval_ref(tl, 0).track, 0);
  EXPECT_EQ(interval_ref(tl, 1).track, 1);
  EXPECT_EQ(interval_ref(tl, 1).interval, 0);
  EXPECT_EQ(interval_ref(tl, 2).track, 0);
  EXPECT_EQ(interval_ref(tl, 2).interval, 1);
}

TEST(ServerValidation, GenerateOptions) {
  int total = 0;
  GenerateOptions g = parse_generate_options(Json(), limits_of(100), &total);
  EXPECT_EQ(total, 100);
  EXPECT_EQ(g.mode, GenerationMode::kStmc);
  g = parse_generate_options(Json::parse(R"({"mode":"sinc-lerp","sampler":"ddim","steps":25,
      "overlap":0.25,"guidance":3,"seed":7})"),
                             limits_of(100), &total);
  EXPECT_EQ(g.mode, GenerationMode::kSincLerp);
  EXPECT_EQ(g.sampler, SamplerKind::kDdim);
  EXPECT_EQ(total, 25);
  EXPECT_EQ(*g.overlap_s, 0.25);
  EXPECT_EQ(g.guidance.value_or(-1), 3);
  EXPECT_EQ(g.seed, 7u);
  const auto field_of = [](const char* json) {
    try {
      parse_generate_options(Json::parse(json), limits_of(100), nullptr);
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 422);
      return e.errors().at(0).field;
    }
    return std::string("accepted");
  };
  EXPECT_EQ(field_of(R"({"mode":"fast"})"), "options.mode");
  EXPECT_EQ(field_of(R"({"sampler":"euler"})"), "options.sampler");
  EXPECT_EQ(field_of(R"({"steps":50})"), "options.steps");  // DDPM runs all 100
  EXPECT_EQ(field_of(R"({"sampler":"ddim","steps":101})"), "options.steps");
  EXPECT_EQ(field_of(R"({"steps":2.5})"), "options.steps");
  EXPECT_EQ(field_of(R"({"overlap":6})"), "options.overlap");
  EXPECT_EQ(field_of(R"({"guidance":"high"})"), "options.guidance");
  EXPECT_EQ(field_of(R"({"seed":-1})"), "options.seed");
  EXPECT_EQ(field_of(R"({"sampler":"hybrid","switch_t":100})"), "options.switch_t");
  EXPECT_EQ(field_of(R"({"sampler":"hybrid","switch_t":0})"), "options.switch_t");
  EXPECT_EQ(field_of(R"({"context":"mine"})"), "options.context");
  EXPECT_EQ(field_of(R"({"context":true})"), "options.context");
  EXPECT_EQ(
      parse_generate_options(Json::parse(R"({"context":"own"})"), limits_of(100), &total).context,
      CropContext::kOwn);
  EXPECT_EQ(field_of(R"({"sampler":"hybrid","steps":20})"), "options.steps");  // all 100
  g = parse_generate_options(Json::parse(R"({"sampler":"hybrid","switch_t":30})"), limits_of(100),
                             &total);
  EXPECT_EQ(g.sampler, SamplerKind::kHybrid);
  EXPECT_EQ(g.switch_t.value_or(-1), 30);
  EXPECT_EQ(total, 100);
  // No "sampler": the model's; with a DDIM model, fewer steps are accepted.
  g = parse_generate_options(Json::parse(R"({"steps":20})"), limits_of(100, SamplerKind::kDdim),
                             &total);
  EXPECT_FALSE(g.sampler);
  EXPECT_EQ(total, 20);
  EXPECT_EQ(field_of(R"({"sede":1})"), "sede");  // typos are named
  EXPECT_EQ(field_of(R"({"sampler":"ddim","steps":0})"), "accepted");
}

TEST(ServerValidation, JsonBodies) {
  try {
    parse_json_body("{\"timeline\": ");
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 400);
  }
  EXPECT_THROW(parse_json_body("[1, 2]"), ApiError);
  EXPECT_EQ(parse_json_body("{\"a\": 1}")["a"], 1);
  const Json err = error_json(ApiError(422, "bad", {FieldError{"bad", 1, 2, "end", 0}}));
  EXPECT_EQ(err["error"], "bad");
  EXPECT_EQ(err["errors"][0]["track"], 1);
  EXPECT_EQ(err["errors"][0]["interval"], 2);
  EXPECT_EQ(err["errors"][0]["field"], "end");
  EXPECT_FALSE(err["errors"][0].contains("line"));
}

// --batch: the running job takes the waiting jobs of its batch_key, in queue order, up to the
// limit; each gets its own seed in options.seeds and its own result; other keys, and jobs
// without a key, wait their turn and run alone.
TEST(ServerJobQueue, BatchesWaitingJobsOfTheSameSettings) {
  Gate gate;
  std::mutex mu;
  std::vector<std::vector<std::string>> runs;  // the timelines' names of each runner call
  std::vector<std::vector<uint64_t>> seeds;
  JobRunner one = [&](const JobRequest& r, const GenerateOptions& o, std::vector<std::string>&) {
    if (r.timeline.name == "hold") gate.wait(o);
    std::lock_guard<std::mutex> l(mu);
    runs.push_back({r.timeline.name});
    seeds.push_back(o.seeds);
    return JobResult(fake_motion(1));
  };
  BatchJobRunner many = [&](const std::vector<const JobRequest*>& rs, const GenerateOptions& o) {
    std::vector<JobResult> out;
    std::lock_guard<std::mutex> l(mu);
    runs.emplace_back();
    for (const JobRequest* r : rs) {
      runs.back().push_back(r->timeline.name);
      out.emplace_back(fake_motion(static_cast<int>(r->options.seed)));
    }
    seeds.push_back(o.seeds);
    return out;
  };
  JobQueue q(one, JobQueueLimits{8, 32, 3}, many);
  const std::string hold = *q.submit(request_named("hold"));
  wait_running(q);
  std::vector<std::string> ids;
  const std::vector<std::pair<std::string, std::string>> jobs = {
      {"a1", "A"}, {"b1", "B"}, {"a2", "A"}, {"none", ""}, {"a3", "A"}, {"a4", "A"}};
  for (size_t k = 0; k < jobs.size(); ++k) {
    JobRequest r = request_named(jobs[k].first);
    r.batch_key = jobs[k].second;
    r.options.seed = 100 + k;
    ids.push_back(*q.submit(std::move(r)));
  }
  gate.open();
  for (const std::string& id : ids) wait_for(q, id, JobStatus::kDone);
  wait_for(q, hold, JobStatus::kDone);
  std::lock_guard<std::mutex> l(mu);
  const std::vector<std::vector<std::string>> want = {
      {"hold"}, {"a1", "a2", "a3"}, {"b1"}, {"none"}, {"a4"}};
  EXPECT_EQ(runs, want);
  EXPECT_EQ(seeds[1], (std::vector<uint64_t>{100, 102, 104}));
  EXPECT_TRUE(seeds[2].empty());  // alone: the plain call
  // Each job got its own result.
  EXPECT_EQ(q.find(ids[0])->motion->n_frames, 100);
  EXPECT_EQ(q.find(ids[2])->motion->n_frames, 102);
  EXPECT_EQ(q.find(ids[4])->motion->n_frames, 104);
}

// Cancelling one job of a running batch drops its result and lets the others finish; when every
// job of the batch is cancelled, the batch itself is asked to stop.
TEST(ServerJobQueue, CancellingInsideABatch) {
  for (const bool all : {false, true}) {
    Gate gate;
    std::atomic<bool> stopped{false};
    JobRunner one = [&](const JobRequest& r, const GenerateOptions& o, std::vector<std::string>&) {
      if (r.timeline.name == "hold") gate.wait(o);
      return JobResult(fake_motion(1));
    };
    BatchJobRunner many = [&](const std::vector<const JobRequest*>& rs, const GenerateOptions& o) {
      // Denoising steps: report progress (where the queue checks the jobs' cancel flags) and
      // stop like the engine when asked to.
      for (int step = 0; step < 2000; ++step) {
        o.progress(step, 2000);
        if (o.cancel && o.cancel->load()) {
          stopped = true;
          throw Error(ErrorCode::kCancelled, "cancelled");
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        if (step == 50) gate.wait(o);  // the test cancels once the batch runs
      }
      return std::vector<JobResult>(rs.size(), JobResult(fake_motion(2)));
    };
    JobQueue q(one, JobQueueLimits{8, 32, 4}, many);
    const std::string hold = *q.submit(request_named("hold"));
    wait_running(q);
    std::vector<std::string> ids;
    for (int k = 0; k < 3; ++k) {
      JobRequest r = request_named("j" + std::to_string(k));
      r.batch_key = "same";
      ids.push_back(*q.submit(std::move(r)));
    }
    Gate* g = &gate;
    g->open();
    wait_for(q, hold, JobStatus::kDone);
    wait_for(q, ids[0], JobStatus::kRunning);
    EXPECT_EQ(q.counts().running, 3);
    q.cancel(ids[1]);
    if (all) {
      q.cancel(ids[0]);
      q.cancel(ids[2]);
    }
    for (size_t k = 0; k < ids.size(); ++k) {
      const bool cancelled = all || k == 1;
      const JobSnapshot s =
          wait_for(q, ids[k], cancelled ? JobStatus::kCancelled : JobStatus::kDone);
      EXPECT_EQ(s.motion == nullptr, cancelled) << k;
    }
    EXPECT_EQ(stopped.load(), all);
  }
}
