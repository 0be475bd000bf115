// `stmc bodyparts train|predict|eval`: the offline body-part predictor (docs/bodyparts.md).
//   train   --data DIR --glove FILE -o FILE   fit it on a dataset's captions + the catalogue
//   predict "text" ... [--model FILE]          print the parts with probabilities
//   eval    --texts FILE [--model FILE]        agreement with hand labels ("text # part # ...")
#include <chrono>
#include <cstdio>
#include <memory>

#include "command.h"
#include "core/file_util.h"
#include "data/body_part_training.h"
#include "stmc/error.h"
#include "stmc/shipped_models.h"
#include "stmc/timeline.h"
#include "text/body_part_fill.h"
#include "text/body_part_phrases.h"
#include "text/body_part_predictor.h"

namespace {

using stmc::text::BodyPartPredictor;

struct BodyPartArgs {
  std::string data, glove, out, model, texts;
  std::vector<std::string> prompts;
  uint64_t seed = 1;
  int phrase_weight = 5;
  stmc::text::BodyPartTrainOptions train;
};

BodyPartPredictor load_model(const std::string& path) {
  return BodyPartPredictor::load(path.empty() ? stmc::default_body_part_model() : path);
}

std::string probs(const stmc::text::BodyPartPrediction& p) {
  std::string s;
  for (int i = 0; i < stmc::kNumBodyParts; ++i) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%s%s %.2f", i ? ", " : "",
                  std::string(stmc::kBodyPartNames[i]).c_str(), static_cast<double>(p.prob[i]));
    s += buf;
  }
  return s;
}

std::string names(stmc::BodyPartSet s) {
  std::string out;
  for (const auto& n : stmc::body_part_names(s)) out += (out.empty() ? "" : " + ") + n;
  return out.empty() ? "(none)" : out;
}

int run_train(const BodyPartArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto ds = stmc::data::dataset_labelled_texts(a.data);
  auto cat = stmc::data::catalogue_labelled_texts(a.seed);
  std::vector<stmc::text::LabelledText> all = ds.train;
  all.insert(all.end(), cat.begin(), cat.end());
  all = stmc::data::unique_labelled_texts(all);
  const size_t n_unique = all.size();
  // The supplementary phrases are few next to thousands of captions: repeated (a weight).
  const auto extra = stmc::text::supplementary_labelled_phrases();
  for (int r = 0; r < a.phrase_weight; ++r) all.insert(all.end(), extra.begin(), extra.end());
  std::printf(
      "training texts: %zu dataset captions (train split) + %zu catalogue texts -> %zu "
      "unique (%d free-text captions skipped), + %zu supplementary phrases x %d\n",
      ds.train.size(), cat.size(), n_unique, ds.skipped_free_text, extra.size(), a.phrase_weight);
  std::fflush(stdout);
  const auto glove = stmc::text::WordVectors::load(a.glove);
  stmc::text::BodyPartTrainReport rep;
  const auto model = BodyPartPredictor::train(all, glove, a.train, &rep);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto held = stmc::data::unique_labelled_texts(ds.held_out);
  int exact = 0;
  for (const auto& e : held) exact += model.predict(e.text).parts == e.parts;
  std::printf(
      "vocabulary %d words, final loss %.4f, train exact %.1f%%, held-out captions "
      "(val+test clips) exact %.1f%% of %zu, %.1f s\n",
      rep.vocabulary, rep.final_loss, 100 * rep.train_exact,
      held.empty() ? 0.0 : 100.0 * exact / static_cast<double>(held.size()), held.size(), secs);
  if (!rep.oov_tokens.empty()) {
    std::printf("training words not in GloVe (%zu):", rep.oov_tokens.size());
    for (const auto& w : rep.oov_tokens) std::printf(" %s", w.c_str());
    std::printf("\n");
  }
  model.save(a.out);
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

int run_predict(const BodyPartArgs& a) {
  if (a.prompts.empty()) stmc::throw_invalid("bodyparts predict: give at least one text");
  const auto model = load_model(a.model);
  for (const auto& t : a.prompts) {
    const auto p = model.predict(t);
    std::printf("%s\n  -> %s   [%s; arm side: %s]\n", t.c_str(), names(p.parts).c_str(),
                probs(p).c_str(), stmc::text::arm_side_name(p.side));
    if (!p.unknown.empty()) {
      std::printf("  unknown words:");
      for (const auto& w : p.unknown) std::printf(" %s", w.c_str());
      std::printf("\n");
    }
  }
  return 0;
}

int run_eval(const BodyPartArgs& a) {
  const auto model = load_model(a.model);
  const auto texts = stmc::data::read_labelled_texts(a.texts);
  if (texts.empty()) stmc::throw_invalid(a.texts + ": no labelled texts");
  int exact = 0;
  int tp[stmc::kNumBodyParts] = {}, fp[stmc::kNumBodyParts] = {}, fn[stmc::kNumBodyParts] = {};
  std::vector<std::string> wrong;
  for (const auto& e : texts) {
    const auto p = model.predict(e.text);
    exact += p.parts == e.parts;
    for (int i = 0; i < stmc::kNumBodyParts; ++i) {
      const auto bp = static_cast<stmc::BodyPart>(i);
      const bool want = stmc::has_body_part(e.parts, bp), got = stmc::has_body_part(p.parts, bp);
      tp[i] += want && got;
      fp[i] += !want && got;
      fn[i] += want && !got;
    }
    if (p.parts != e.parts)
      wrong.push_back("  '" + e.text + "': labelled " + names(e.parts) + ", predicted " +
                      names(p.parts) + "   [" + probs(p) + "]");
  }
  const double n = static_cast<double>(texts.size());
  std::printf("exact-set agreement: %d / %zu = %.1f%%\n", exact, texts.size(), 100 * exact / n);
  std::printf("%-10s %9s %6s %6s %6s\n", "part", "accuracy", "TP", "FP", "FN");
  for (int i = 0; i < stmc::kNumBodyParts; ++i)
    std::printf("%-10s %8.1f%% %6d %6d %6d\n", std::string(stmc::kBodyPartNames[i]).c_str(),
                100 * (n - fp[i] - fn[i]) / n, tp[i], fp[i], fn[i]);
  if (!wrong.empty()) {
    std::printf("disagreements (%zu):\n", wrong.size());
    for (const auto& w : wrong) std::printf("%s\n", w.c_str());
  }
  return 0;
}

STMC_REGISTER_COMMAND(
    "bodyparts", "Predict the body parts of prompt texts (train, predict, eval)",
    [](CLI::App* sub) {
      auto a = std::make_shared<BodyPartArgs>();
      sub->require_subcommand(1);
      CLI::App* train = sub->add_subcommand("train", "Fit the predictor (seconds)");
      train->add_option("--data", a->data, "dataset folder of `stmc data build` (index.json)")
          ->required()
          ->check(CLI::ExistingDirectory);
      train->add_option("--glove", a->glove, "GloVe word vectors (.txt or .txt.xz)")
          ->required()
          ->check(CLI::ExistingFile);
      train->add_option("-o,--out", a->out, "output .safetensors")->required();
      train->add_option("--seed", a->seed, "catalogue caption seed")->capture_default_str();
      train
          ->add_option("--phrase-weight", a->phrase_weight,
                       "copies of the supplementary phrases (0: dataset + catalogue only)")
          ->capture_default_str();
      train->add_option("--epochs", a->train.epochs, "full-batch Adam steps")
          ->capture_default_str();
      train->add_option("--vocab-top", a->train.vocab_top, "most frequent GloVe words kept")
          ->capture_default_str();
      CLI::App* predict = sub->add_subcommand("predict", "Print the predicted parts of texts");
      predict->add_option("texts", a->prompts, "prompt texts")->required();
      predict->add_option("--model", a->model, "model file (default: the shipped one)")
          ->check(CLI::ExistingFile);
      CLI::App* eval = sub->add_subcommand("eval", "Agreement with hand-labelled texts");
      eval->add_option("--texts", a->texts, "labelled texts, 'text # part # part' per line")
          ->required()
          ->check(CLI::ExistingFile);
      eval->add_option("--model", a->model, "model file (default: the shipped one)")
          ->check(CLI::ExistingFile);
      return [a, train, predict]() -> int {
        if (train->parsed()) return run_train(*a);
        if (predict->parsed()) return run_predict(*a);
        return run_eval(*a);
      };
    });

}  // namespace
