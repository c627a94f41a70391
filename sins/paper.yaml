# What Ram & Santamaria (1997) report in section 5, in one place. `sins reproduce` reads
# it to put the paper's numbers beside ours; nothing is tuned to it. Each entry names the
# section, table, equation or figure it comes from (Artificial Intelligence 90, 1997).
source: "A. Ram and J. C. Santamaria, Continuous case-based reasoning, Artificial Intelligence 90 (1997) 25-77"
version: 1

study1:                     # 5.2-5.4: max cases C x max case size S x experience E, 15 % world
  section: "5.2-5.4"
  clutter: 0.15
  learners: 5               # 5.2: the median of five independent runs per condition
  table1:                   # best subsets: the best model of each size
    - {k: 1, r2: 53.9, r2_adj: 53.8, sigma: 11.031, terms: [experience]}
    - {k: 2, r2: 66.7, r2_adj: 66.5, sigma: 9.394, terms: [max_cases, experience]}
    - {k: 3, r2: 73.7, r2_adj: 73.6, sigma: 8.346, terms: [max_cases, experience, max_cases:experience]}
    - {k: 4, r2: 75.9, r2_adj: 75.7, sigma: 8.002, terms: [max_cases, experience, max_cases:experience, max_cases^2]}
    - {k: 5, r2: 77.5, r2_adj: 77.3, sigma: 7.732, terms: [max_cases, experience, max_cases:experience, max_cases^2, experience^2]}
    - {k: 6, r2: 79.0, r2_adj: 78.8, sigma: 7.482, terms: [max_cases, max_case_size, experience, max_cases:experience, max_cases^2, experience^2]}
    - {k: 7, r2: 79.3, r2_adj: 79.0, sigma: 7.434, terms: [max_cases, max_case_size, experience, max_cases:experience, max_case_size:experience, max_cases^2, experience^2]}
    - {k: 8, r2: 79.6, r2_adj: 79.2, sigma: 7.402, terms: [max_cases, max_case_size, experience, max_cases:experience, max_case_size:experience, max_cases^2, max_case_size^2, experience^2]}
    - {k: 9, r2: 79.8, r2_adj: 79.4, sigma: 7.372, terms: [max_cases, max_case_size, experience, max_cases:max_case_size, max_cases:experience, max_case_size:experience, max_cases^2, max_case_size^2, experience^2]}
  table2:                   # coefficients on standardised factors (s per standard deviation)
    Intercept:                {symbol: "β0",   value: 72.23, se: 0.78, p: 0.000, ci: [70.70, 73.77]}
    experience:               {symbol: "β_E",  value: -11.92, se: 0.34, p: 0.000, ci: [-12.58, -11.26]}
    max_cases:                {symbol: "β_C",  value: -5.79, se: 0.34, p: 0.000, ci: [-6.45, -5.13]}
    max_case_size:            {symbol: "β_S",  value: 1.97, se: 0.34, p: 0.000, ci: [1.31, 2.63]}
    experience^2:             {symbol: "β_EE", value: 2.33, se: 0.38, p: 0.000, ci: [1.59, 3.07]}
    max_cases^2:              {symbol: "β_CC", value: 2.99, se: 0.42, p: 0.000, ci: [2.16, 3.82]}
    max_case_size^2:          {symbol: "β_SS", value: -0.95, se: 0.42, p: 0.024, ci: [-1.78, -0.12]}
    max_cases:experience:     {symbol: "β_CE", value: -4.32, se: 0.34, p: 0.000, ci: [-4.99, -3.66]}
    max_case_size:experience: {symbol: "β_SE", value: -0.91, se: 0.34, p: 0.008, ci: [-1.57, -0.24]}
    max_cases:max_case_size:  {symbol: "β_CS", value: 0.74, se: 0.34, p: 0.028, ci: [0.08, 1.41]}
  table3:                   # regression ANOVA
    regression: {df: 9, ss: 100675.7, ms: 11186.2, f: 205.824, p: 7.1e-157}
    residual: {df: 470, ss: 25543.7, ms: 54.3}
    total: {df: 479, ss: 126219.4}
  r2: 79.8                  # 5.3 and 5.9, percent
  sigma: 7.372
  n: 480
  eq2: {intercept: 0.80, slope: 0.75}   # C' = 0.80 + 0.75 E' (as printed)
  eq3: {intercept: 0.05, slope: 0.41}   # S' = 0.05 + 0.41 E' (as printed)
  fig5: {constant_variance: true, normal_residuals: true}   # 5.4
  fig6: {early_case_length: 3}          # 5.6: early cases hold 2 or 3 associations
  fig7: {optimum_experience: 20}        # 5.6: performance approaches its optimum around E = 20

robustness:                 # 5.5: the best configuration of study 1 on a 20 % world
  section: "5.5"
  clutter: 0.20
  experience: 20            # the configuration optimises the model at E = 20 (E' = 0.52)
  config: {max_cases: 43, max_case_size: 11}
  config_std: {max_cases: 1.19, max_case_size: 0.26, experience: 0.52}   # C', S', E' (5.5)
  table4:                   # Eq. 4: T = α0 + α_E E' + α_EE E'^2
    Intercept:    {symbol: "α0",   value: 80.2, se: 0.71, p: 0.000, ci: [78.57, 81.47]}
    experience:   {symbol: "α_E",  value: -2.86, se: 0.48, p: 0.000, ci: [-3.84, -1.87]}
    experience^2: {symbol: "α_EE", value: 2.53, se: 0.55, p: 0.000, ci: [1.41, 3.65]}
  alpha_e_15: -17.30        # 5.5: "reduced from -17.30 to -2.86" (the 15 % world's rate)

study2:                     # 5.7: input representation x adaptation method, 15 % world
  section: "5.7"
  best: {representation: high, adaptation: stochastic}
  best_time: 51.73          # s, at E = 15
  best_experience: 15
  interaction: false        # "no interaction between ... input representations and ... adaptation"
  high_better: true         # high-level inputs help independent of the adaptation method
  select_best_faster: true  # stochastic converges more slowly ...
  stochastic_rate: -12.79   # ... (beta = -12.79 s/experience)
  stochastic_better_late: true   # ... but ends better
  r2: 65.3                  # 5.9

no_reward:                  # 5.9: learning from internal (consistency) reward only
  section: "5.9"
  improves_navigation: false
  gains: zero               # "SINS reduced all schema gains to zero"

study3:                     # 5.8: Denning MRV-III, 20 trials, 300 s limit, lab room (Fig. 8)
  section: "5.8"
  trials: 20
  time_limit: 300
  config: {representation: high, adaptation: select-best}
  time_first: 300           # s: trials 1 and 2 did not reach the goal (stopped at 5 min)
  time_late: 120            # s: "about 2 minutes after the first 10 trials"
  time_settled_by: 10
  virtual_collisions_first: 60
  virtual_collisions_late: 10
  virtual_collisions_settled_by: 15
