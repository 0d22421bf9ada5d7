// The C25K coach (paper 000) as the tablet shows it: taught, with the full coaching panels.
export default {
  panel: "coach",
  noun: null, // its tab says the week and run instead
  title: "Couch-to-5K coach",
  stop: { type: "session.stop" },
  describe() {
    return null;
  },
  now() {
    return null;
  },
  odds() {
    return null;
  },
};
