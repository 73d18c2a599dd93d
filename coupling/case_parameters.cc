#include <coupling/case_parameters.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/utilities.h>

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <map>
#include <regex>
#include <sstream>

namespace coupling
{
  namespace
  {
    /// deal.II's exception text is indented and wrapped; one line reads better
    /// after "error: ".
    std::string collapse_whitespace(const std::string &text)
    {
      std::string result = std::regex_replace(text, std::regex("\\s+"), " ");
      const auto first = result.find_first_not_of(' ');
      const auto last = result.find_last_not_of(' ');
      return first == std::string::npos ? "" : result.substr(first, last - first + 1);
    }

    /// Shortest text that reads back as the same double for the values a user types.
    std::string format(double value)
    {
      std::ostringstream text;
      text << std::setprecision(15) << value;
      return text.str();
    }

    std::string join(const std::vector<std::string> &parts, const std::string &separator)
    {
      std::string joined;
      for (const auto &part : parts)
        joined += (joined.empty() ? "" : separator) + part;
      return joined;
    }

    std::string trim(const std::string &text)
    {
      const auto first = text.find_first_not_of(" \t\r");
      const auto last = text.find_last_not_of(" \t\r");
      return first == std::string::npos ? "" : text.substr(first, last - first + 1);
    }

    bool starts_with_word(const std::string &line, const std::string &word)
    {
      return line.size() > word.size() && line.rfind(word, 0) == 0 && line[word.size()] == ' ';
    }

    /// The "set" lines of a parameter file, read as ParameterHandler reads
    /// them (comments after '#', lines joined at a trailing backslash, "subsection"
    /// and "end" in either case), keyed "Section/Name". deal.II keeps the
    /// last of two lines that set one parameter without a word, so that the
    /// first, which the user may be looking at, is silently void: refused
    /// here, naming both lines. Returns the number of "set" lines.
    std::size_t refuse_repeated_keys(const std::string &text, const std::string &source)
    {
      std::istringstream input(text);
      std::vector<std::string> sections;
      std::map<std::string, int> first_line; // by key
      std::size_t n_set = 0;
      std::string physical;
      for (int number = 1; std::getline(input, physical); ++number)
        {
          const int line_number = number;
          std::string line = physical;
          while (!trim(line).empty() && trim(line).back() == '\\' && std::getline(input, physical))
            {
              line = trim(line);
              line.pop_back();
              line += physical;
              ++number;
            }
          line = line.substr(0, line.find('#'));
          std::replace(line.begin(), line.end(), '\t', ' ');
          line = trim(line);
          if (starts_with_word(line, "subsection") || starts_with_word(line, "SUBSECTION"))
            sections.push_back(trim(line.substr(10)));
          else if ((line == "end" || line == "END") && !sections.empty())
            sections.pop_back();
          else if (starts_with_word(line, "set") || starts_with_word(line, "SET"))
            {
              ++n_set;
              const std::string name = trim(line.substr(4, line.find('=') - 4));
              const std::string key = join(sections, "/") + (sections.empty() ? "" : "/") + name;
              const auto [earlier, first] = first_line.emplace(key, line_number);
              if (!first)
                throw base::InputError("Line <" + std::to_string(earlier->second) + "> and line <" +
                                       std::to_string(line_number) + "> of file <" + source +
                                       ">: both set " + key +
                                       "; the last would silently replace the first: give it once");
            }
        }
      return n_set;
    }
  } // namespace

  void OutputParameters::validate() const
  {
    base::require_in_range("Output/Interval", interval, interval_range);
    base::require_in_range("Output/Checkpoint interval", checkpoint_interval,
                           checkpoint_interval_range);
    base::require_in_range("Output/Snapshots per rotation",
                           static_cast<double>(snapshots_per_rotation),
                           snapshots_per_rotation_range);
    base::require_in_range("Output/Displacement lag", displacement_lag, displacement_lag_range);
    base::require_in_range("Output/Displacement lags", static_cast<double>(displacement_lags),
                           displacement_lags_range);
  }

  CaseParameters::CaseParameters()
  {
    declare_parameters();
  }

  void CaseParameters::declare_parameters()
  {
    declare_sample();
    declare_drum();
    declare_dem();
    declare_output();
    declare_observables();
    declare_coarse_graining();
    declare_continuum();
    declare_lammps_dump();
  }

  void CaseParameters::declare_sample()
  {
    enter("Sample");
    add("Number of particles", sample.n_particles, sample.n_particles_range,
        "Number of spheres N_p in the drum (seed: 50,000).");
    add("Size ratio", sample.size_ratio, "1", sample.size_ratio_range,
        "alpha = d_max / d_min of the size distribution P(d) ~ d^-3 (seed eq. 4; seed: 2 to 5).");
    add("Minimum diameter", sample.minimum_diameter, "m", sample.minimum_diameter_range,
        "Smallest particle diameter d_min (seed: 10 um).");
    add("Size distribution", sample.size_distribution, dem::size_distribution_names,
        "discrete: the classes of Sample/Number of size classes, diameters equally spaced in d, "
        "counts proportional to d^-3 (as the reference scene of bench/dem_vs_liggghts.py); "
        "continuous: every diameter drawn from the seed's eq. 4, P(d) ~ d^-3 on [d_min, d_max], "
        "and binned into that many classes of equal width for the placement and the "
        "observables. The drum is sized by the form in use (Drum/Diameter).");
    add("Number of size classes", sample.n_size_classes, sample.n_size_classes_range,
        "Size classes of the discrete distribution, diameters equally spaced in d between "
        "d_min and d_max, equal volume per class.");
    add("Filling degree", sample.filling_degree, "1", sample.filling_degree_range,
        "Bulk volume of the bed (at a solid fraction of 0.6) over the drum volume (seed: 0.2).");
    add("Random seed", sample.random_seed, sample.random_seed_range,
        "Seed of the one random generator from which every random draw of a run comes.");
    add("Start state", sample.start_state,
        "LAMMPS data file (atom_style granular, as LIGGGHTS' write_data and this engine write "
        "it; a path from the working directory) of the packing to turn the drum from: the run "
        "skips filling and settling and starts turning at once, with the file's velocities and "
        "spins where it has a Velocities section (at rest otherwise; tangential springs start "
        "unloaded). Its atom count must be Sample/Number of particles, atom type k the k-th size "
        "class, every diameter one of the case's classes, the density DEM/Density and every "
        "sphere inside the drum. Empty: fill the drum and let the bed settle.");
    leave();
  }

  void CaseParameters::declare_drum()
  {
    enter("Drum");
    add("Diameter", drum.diameter, "m", drum.diameter_range,
        "Inner drum diameter d_c. 0: computed from the number of particles, the size "
        "distribution and the filling degree, with the bed's bulk solid fraction 0.6 and the "
        "sample's expected solid volume in the form of Sample/Size distribution (the continuous "
        "form holds about twice the volume of the five-class discrete one at alpha = 5) (seed: "
        "1480 um at alpha = 2 to 1800 um at alpha = 5).");
    add("Length", drum.length, "m", drum.length_range,
        "Axial length 2L between the lateral walls. 0: the diameter times "
        "'Length to diameter ratio'.");
    add("Length to diameter ratio", drum.length_to_diameter_ratio, "1",
        drum.length_to_diameter_ratio_range,
        "2L / d_c when the length is computed (the seed does not give 2L).");
    add("Froude number", drum.froude_number, "1", drum.froude_number_range,
        "Fr = Omega^2 d_c / g, with d_c the diameter, as the seed writes it; sets the "
        "rotation rate Omega (seed: 0.25).");
    add("Rotations", drum.rotations, "1", drum.rotations_range,
        "Drum rotations after settling (seed: 20).");
    add("Settling energy fraction", drum.settling_energy_fraction, "1",
        drum.settling_energy_fraction_range,
        "The bed counts as settled, and the drum starts to turn, once the kinetic energy per "
        "particle is below this fraction of m(d_min) g d_min, checked at output times from "
        "sqrt(2 d_c / g) on, the time of a fall through the drum (the filled bed starts at "
        "rest).");
    add("Maximum settling time", drum.maximum_settling_time, "s", drum.maximum_settling_time_range,
        "Simulated time after which the drum turns even if the bed has not settled (a warning "
        "in summary.json says so).");
    leave();
  }

  void CaseParameters::declare_dem()
  {
    enter("DEM");
    add("Time step", simulation.time_step, "s", simulation.time_step_range,
        "Time step dt of the particle integrator (seed: 1e-7 s).");
    add("Contact model", simulation.contact.contact_model, dem::contact_model_names,
        "linear: the seed's linear spring-dashpot, k_n and k_t with the dashpots below; "
        "hertz-mindlin: Hertz's normal force 4/3 E* sqrt(R*) delta^(3/2), Mindlin's no-slip "
        "tangential stiffness 8 G* sqrt(R* delta) and dashpots that give every pair the "
        "restitution coefficient below at every impact velocity (Young's modulus, Poisson's "
        "ratio and Restitution coefficient; the stiffnesses, dampings and the damping model "
        "are then not used).");
    add("Normal stiffness", simulation.contact.normal_stiffness, "N/m",
        simulation.contact.stiffness_range, "Normal spring constant k_n (seed: 100 N/m).");
    add("Tangential stiffness", simulation.contact.tangential_stiffness, "N/m",
        simulation.contact.stiffness_range, "Tangential spring constant k_t (seed: 80 N/m).");
    add("Normal damping", simulation.contact.normal_damping, "N s/m",
        simulation.contact.damping_range,
        "Normal dashpot coefficient gamma_n, the same for every pair (seed: 5e-5 N s/m).");
    add("Tangential damping", simulation.contact.tangential_damping, "N s/m",
        simulation.contact.damping_range,
        "Tangential dashpot coefficient gamma_t, the same for every pair (seed: 5e-5 N s/m).");
    add("Friction coefficient", simulation.contact.friction_coefficient, "1",
        simulation.contact.friction_coefficient_range,
        "Coulomb friction coefficient mu, particle-particle and particle-wall (seed: 0.5).");
    add("Density", simulation.density, "kg/m^3", simulation.density_range,
        "Particle density (seed: 3500 kg/m^3).");
    add("Dashpot integration", simulation.contact.dashpot_integration,
        dem::dashpot_integration_names,
        "explicit: the dashpot force from the current relative velocity, stable only for "
        "dt < 2 m*/gamma (3.7e-8 s for the seed's smallest pair); implicit: an update of the "
        "damped relative velocity that is stable for any dt.");
    add("Damping model", simulation.contact.damping_model, dem::damping_model_names,
        "absolute: gamma_n and gamma_t as given, the same for every pair (the seed's); "
        "restitution: gamma_n of each pair from its reduced mass so that every pair has the "
        "restitution coefficient below (LAMMPS' coeff_restitution), gamma_t scaled from it as "
        "gamma_t/gamma_n above.");
    add("Restitution coefficient", simulation.contact.restitution_coefficient, "1",
        simulation.contact.restitution_range,
        "Normal restitution of every pair with the restitution damping model or Hertz-Mindlin, "
        "for the clipped force (the contact ends when the force reaches zero).");
    add("Young's modulus", simulation.contact.young_modulus, "Pa",
        simulation.contact.young_modulus_range,
        "E of particles and walls, one material (Hertz-Mindlin); the default gives a 10 um "
        "pair at an overlap of 1 % of its diameter the tangent stiffness 100 N/m, the seed's "
        "k_n.");
    add("Poisson's ratio", simulation.contact.poisson_ratio, "1",
        simulation.contact.poisson_ratio_range, "nu of particles and walls (Hertz-Mindlin).");
    add("Class pair coefficients", simulation.contact.class_pair_coefficients,
        "Contact parameters of particular pairs of size classes, in place of the values above "
        "for those contacts: entries separated by ';', each 'A B: key value, key value' with A "
        "and B size classes counted from 0 (the smallest) or 'wall', keys among normal "
        "stiffness, tangential stiffness, normal damping, tangential damping, friction "
        "coefficient, restitution coefficient, young's modulus, poisson's ratio. Example: "
        "'0 4: friction coefficient 0.3; 0 wall: friction coefficient 0.6'. Empty: every pair "
        "the same.");
    add("Allow unstable time step", simulation.allow_unstable_time_step,
        "Run even when the time step exceeds a stability limit that would refuse it (to study "
        "the failure); the run reports the limits it exceeded.");
    add("Allow time step beyond cluster limits", simulation.allow_beyond_cluster_limits,
        "Run a time step beyond the spring limits of a packed cluster of the smallest class "
        "(6 or 12 contacts; the seed's dt is), still refusing one beyond a single pair's; the "
        "run warns on the console and in summary.json.");
    add("Neighbour skin", simulation.neighbor_skin, "d_min", simulation.neighbor_skin_range,
        "Verlet skin in units of d_min: pairs closer than this are tracked, and the lists are "
        "rebuilt once a particle has moved half of it.");
    add("Maximum overlap", simulation.maximum_overlap, "d_min", simulation.maximum_overlap_range,
        "A blow-up: an overlap above this share of d_min stops the run with exit status 3 (the "
        "seed keeps overlaps below 0.01 d_min).");
    add("Wall model", simulation.wall_model, dem::wall_model_names,
        "mesh: the drum shell as triangles, as the seed's tetrahedral drum; analytic: an exact "
        "cylinder. Both with two flat lateral walls, all turning with the drum, unless DEM/Axial "
        "boundary is periodic.");
    add("Axial boundary", simulation.axial_boundary, dem::axial_boundary_names,
        "walls: two flat lateral walls at the drum's ends (the seed's); periodic: none, the bed "
        "periodic along the axis with the drum's length as period, a slice of the middle of a "
        "long drum (no axial zones form; the length must exceed 2 (d_max + skin), twice the reach "
        "of "
        "a pair of the largest particles).");
    add("Wall mesh segments", simulation.wall_mesh_segments, simulation.wall_mesh_segments_range,
        "Segments around the generated shell (two triangles each).");
    add("Wall mesh file", simulation.wall_mesh_file,
        "STL file (ASCII or binary) of the whole drum, shell and end caps, axis along y through "
        "the origin, used instead of the generated shell and lateral walls with the mesh wall "
        "model; its size replaces Drum/Diameter and Drum/Length. Empty: generated.");
    leave();
  }

  void CaseParameters::declare_output()
  {
    enter("Output");
    add("Directory", output.directory,
        "Folder of the run's results. Empty: output/<case folder name> in the working "
        "directory. The command line's --output replaces it, and so does, for a run --from "
        "DIR, DIR/fit_run or DIR/continuum_run.");
    add("Interval", output.interval, "s", output.interval_range,
        "Simulated time between two outputs of observables and snapshots.");
    add("Checkpoint interval", output.checkpoint_interval, "s", output.checkpoint_interval_range,
        "Wall time between two checkpoints (<output>/checkpoint.h5, written at an output time, "
        "atomically), from which --resume continues; 0: at every output.");
    add("Snapshots per rotation", output.snapshots_per_rotation,
        output.snapshots_per_rotation_range,
        "Particle snapshots with their contacts (snapshots/rotation_N.h5, or rotation_N_M.h5 "
        "for the M-th of each rotation), written at the first output after each 1/n of a "
        "rotation: the coarse-graining stage's input, whose time averages have as many "
        "samples. At most one per output interval.");
    add("Displacement lag", output.displacement_lag, "rotations", output.displacement_lag_range,
        "Time between the lagged snapshots that follow each snapshot (particles only, "
        "snapshots/lagged/NAME_lag_J.h5 at J lags after NAME.h5): the mean-square displacements "
        "from which the fit stage finds the diffusion coefficient A.");
    add("Displacement lags", output.displacement_lags, output.displacement_lags_range,
        "Lagged snapshots after each snapshot; 0: none, and no kinematic fit of A.");
    leave();
  }

  void CaseParameters::declare_observables()
  {
    enter("Observables");
    add("Averaging start", observables.averaging_start, "rotations",
        observables.averaging_start_range,
        "Number of rotations N_r from which the time averages (slope, zone shares, velocity "
        "fields, forces, stress profiles) run to the end, as the seed averages from N_r = 5; a "
        "run that ends before twice this averages over its second half.");
    add("Mixing cell size", observables.mixing_cell_size, "d_max",
        observables.mixing_cell_size_range,
        "Side of the cubic sampling cells of the mixing indices (Lacey, relative standard "
        "deviation, Danckwerts), in units of the largest diameter: a cell must hold several of "
        "the largest particles for the random-mixture reference to mean anything (cells of about "
        "one d_max give Lacey indices above 1). Cells whose solid volume is below half of what "
        "the bed's solid fraction 0.6 puts in them (at the bed's edges) are left out.");
    add("Bin size", observables.bin_size, "d_max", observables.bin_size_range,
        "Side of the bins of the velocity fields, of the free surface's columns and of the "
        "stress profiles, in units of the largest diameter.");
    add("Surface fit share", observables.surface_fit_share, "1",
        observables.surface_fit_share_range,
        "Middle share of the free surface's extent along x to which the line of the dynamic "
        "slope angle is fitted, leaving out its ends at the drum wall.");
    leave();
  }

  void CaseParameters::declare_coarse_graining()
  {
    enter("Coarse graining");
    add("Kernel", coarse_graining.kernel, kernel_names,
        "lucy: the polynomial (1 + 3r/c)(1 - r/c)^3 with cutoff c = 2w, smooth at its cutoff "
        "(MercuryCG's convention); gaussian: exp(-r^2/2w^2) cut off at 3w and normalised on "
        "that support (its 1 % jump at the cutoff limits the grid quadrature).");
    add("Width", coarse_graining.width, "mean diameters or m, as Width unit",
        coarse_graining.width_range,
        "Kernel width w. Fields are insensitive to it between about 1 and 2 mean diameters in "
        "the bulk (docs/coarse_graining.md); narrower kernels resolve single particles, wider "
        "ones smear the flowing layer.");
    add("Width unit", coarse_graining.width_unit, width_unit_names,
        "Unit of Width: the volume-weighted mean diameter sum V_i d_i / sum V_i of the first "
        "snapshot (the continuum model's d-bar; a number mean, 12 um at alpha = 5, would leave "
        "the largest particles, 50 um, as points), or metres.");
    add("Grid spacing", coarse_graining.grid_spacing, "w", coarse_graining.grid_spacing_range,
        "Node spacing of every grid in units of w; at w/4 or finer the Lucy kernel's grid "
        "integral keeps the mass to 1e-6.");
    add("Slab half length", coarse_graining.slab_half_length, "m",
        coarse_graining.slab_half_length_range,
        "The cross-section averages over |y| below this (particles by centre, contacts by "
        "contact point); 0: over the whole drum length.");
    add("Volume grid", coarse_graining.volume_grid,
        "Also coarse-grain on a 3-D grid over the whole drum (fields/volume.h5); costly: the "
        "cost grows with the number of nodes within the cutoff of each particle.");
    add("Contact stress", coarse_graining.contact_stress,
        "Compute the contact stress, sum of l (x) f psi over the contacts with the kernel's "
        "integral psi along each branch vector (particle-particle and particle-wall).");
    add("Reference solid fraction", coarse_graining.reference_solid_fraction, "1",
        coarse_graining.reference_solid_fraction_range,
        "The 1-D profiles are means over the bed's slice at each coordinate, whose bulk volume "
        "is taken as its solid volume over this fraction, as the DEM's stress profiles do.");
    add("Mesh refinements", coarse_graining.mesh_refinements,
        coarse_graining.mesh_refinements_range,
        "Global refinements of the bed's mesh (the circular segment below the fitted free "
        "surface, 4 cells before refinement, 4^(n+1) after); the averaged fields are projected "
        "onto it.");
    add("Element degree", coarse_graining.element_degree, coarse_graining.element_degree_range,
        "Degree of the continuous Lagrange elements of the L2 projection onto the bed mesh (the "
        "mapping of the curved drum wall has one degree more).");
    leave();
  }

  void CaseParameters::declare_continuum()
  {
    enter("Continuum");
    add("Kinematics", continuum.kinematics, kinematics_source_names,
        "dem fields: the averaged coarse-grained velocity, made divergence-free with no flux "
        "through the bed's boundary by the stream-function projection, and shear rate; flowing "
        "layer: the analytic layer of Layer thickness over the bed in solid-body rotation.");
    add("Layer thickness", continuum.layer_thickness, "L_f", continuum.layer_thickness_range,
        "delta_0 of the flowing layer in units of its half-length L_f.");
    add("Slope angle", continuum.slope_angle, "deg", continuum.slope_angle_range,
        "The free surface's angle from the horizontal when there are no DEM fields (the bed "
        "then holds Sample/Filling degree of the drum's cross-section).");
    add("Direction", continuum.direction, segregation_direction_names,
        "e, the direction large particles move in: the free surface's normal, or down the "
        "coarse-grained pressure gradient, (-grad p + g_0 n) / |-grad p + g_0 n|.");
    add("Pressure gradient scale", continuum.pressure_gradient_scale, "rho_bulk g",
        continuum.pressure_gradient_scale_range,
        "g_0 of Direction = pressure gradient, in units of the bulk density (0.6 of the "
        "particles') times g: where |grad p| is far below it, e is the surface's normal.");
    add("Closure", continuum.closure, continuum::closure_names,
        "polydisperse: w_k = S gammadot ln(d_k / dbar) (Schlick et al. 2016), corrected so "
        "that sum c_k w_k = 0; bidisperse: w_l = S gammadot (1 - c_l), two classes (Sample/Number "
        "of size classes = 2); per "
        "class: w_k = S gammadot (p_k - sum_j c_j p_j), ln d_k replaced by a profile p_k, the "
        "kinematic fit's class by class (with Model coefficients = case, Class segregation "
        "profile), scaled so that p_last - p_first = ln(d_last / d_first).");
    add("Class segregation profile", continuum.class_profile, "any",
        "p_k of the per-class closure, one per size class from the smallest, with Model "
        "coefficients = case (for example the kinematic fit's "
        "fit.kinematic.class_segregation_lengths_m of an earlier run); only its shape counts.");
    add("Model coefficients", continuum.coefficients, coefficient_source_names,
        "inverse fit: the fit stage (full and fit modes) fits S and A to the coarse-grained "
        "snapshots with the continuum in the loop, from the kinematic S and A, and the "
        "continuum runs with them; kinematic fit: the kinematic S and A; case: the two values "
        "below. Where there are no lagged snapshots for the kinematic A, and without a fit "
        "(--mode continuum), the values below.");
    add("Inverse fit target", continuum.inverse_fit_target, inverse_fit_target_names,
        "fields: the inverse fit minimises the rms of c_k - c_k(DEM) over the bed, the classes "
        "and the snapshots; shares: the rms over the snapshots of zone D's share and the radial "
        "segregation index against the coarse-grained DEM's, relative to the DEM's zone D gain "
        "and final index (the comparison's measures, docs/fit.md).");
    add("Inverse fit maximum runs", continuum.inverse_fit_maximum_runs,
        continuum.inverse_fit_maximum_runs_range,
        "Continuum runs after which the inverse fit stops at the end of its step (a step "
        "takes four); fit.inverse.status then says so.");
    add("Segregation coefficient", continuum.segregation_coefficient, "1",
        continuum.segregation_coefficient_range,
        "C in S = C d_min (0.26 from Fan et al. 2014 for S = C d_s ln R in the bidisperse "
        "form).");
    add("Diffusion coefficient", continuum.diffusion_coefficient, "1",
        continuum.diffusion_coefficient_range, "A in D = A gammadot dbar^2 (0.042, Fan et al.).");
    add("Minimum diffusivity", continuum.minimum_diffusivity, "A Omega dbar^2",
        continuum.minimum_diffusivity_range,
        "D_min added to D everywhere, in units of A Omega dbar^2 with dbar the sample's mean "
        "diameter: it keeps D positive where the bed turns as a solid body.");
    add("Dimension", continuum.dimension, continuum.dimension_range,
        "2: the cross-section; 3: the bed over the drum's length, the kinematics of the "
        "cross-section extruded along it.");
    add("Mesh refinements", continuum.mesh_refinements, continuum.mesh_refinements_range,
        "Global refinements of the bed's mesh (4^(n+1) cells in 2-D).");
    add("Layer refinements", continuum.layer_refinements, continuum.layer_refinements_range,
        "Further refinements of the cells in the flowing layer (where the shear rate exceeds a "
        "tenth of its largest value): the layer is thin, the bed below turns as a solid body.");
    add("Axial layers", continuum.axial_layers, continuum.axial_layers_range,
        "In 3-D, the layers of cells along the drum's length; 0: cells about as long as the "
        "cross-section's are wide. The extruded kinematics do not vary along the axis, so a few "
        "layers (a multiple of 5, to keep the zones A, B, C whole) resolve what does, the initial "
        "mixture (docs/performance.md).");
    add("Element degree", continuum.element_degree, continuum.element_degree_range,
        "Degree of the continuous Lagrange elements of the concentrations.");
    add("Stabilisation", continuum.stabilisation, continuum::stabilisation_names,
        "supg: streamline-upwind Petrov-Galerkin along the mixture velocity; galerkin: none "
        "(oscillates at cell Peclet numbers above 1).");
    add("Discontinuity capturing", continuum.discontinuity_capturing,
        "Add the residual viscosity min(0.25 h |b|, 8 h^2 |R|), the same for all classes, "
        "where the concentrations have fronts the mesh cannot resolve.");

    add("Time scheme", continuum.time_scheme, continuum::time_scheme_names,
        "Implicit scheme of second order; BDF2 starts with a backward Euler step.");
    add("Time step", continuum.time_step, "drum periods", continuum.time_step_range,
        "Fixed time step; 0.02 keeps zone D's share within 0.1 percentage points of 0.0025 "
        "in the quick case (docs/performance.md). With a DEM run behind it, it is shortened "
        "to the largest step that divides the DEM's Output/Interval, so that the steps land "
        "on the snapshots the continuum is compared with (summary.json's time_step_s).");
    add("Nonlinear tolerance", continuum.nonlinear_tolerance, "1", continuum.tolerance_range,
        "Newton iterations of a step stop when no nodal concentration changes by more than "
        "this; the step fails (exit status 3) if 50 do not reach it.");
    add("Newton forcing term", continuum.newton_forcing_term, "1", continuum.tolerance_range,
        "GMRES in a Newton iteration stops when its residual is this fraction of the nonlinear "
        "residual it starts from (inexact Newton).");
    add("Rotations", continuum.rotations, "1", continuum.rotations_range,
        "Drum rotations the continuum runs for; 0: Drum/Rotations.");
    add("Output interval", continuum.output_interval, "drum periods",
        continuum.output_interval_range,
        "Between the VTU outputs and the rows of continuum/zone_shares.csv.");
    add("Initial mixture", continuum.initial_mixture, initial_mixture_names,
        "first snapshot: the coarse-grained concentrations of the DEM's first snapshot after "
        "settling (in 3-D those of fields/volume.h5 where the DEM wrote it, with Coarse "
        "graining/Volume grid = true, averaged over each node's axial layers; else the "
        "cross-section's along the whole length); "
        "uniform: the sample's mean composition.");
    leave();
  }

  void CaseParameters::declare_lammps_dump()
  {
    enter("LAMMPS dump");
    add("File pattern", lammps_dump.file_pattern,
        "Which files of the folder of --from are LAMMPS/LIGGGHTS text dumps (used when that "
        "folder has no summary.json): a file name pattern with * and ?. Each file holds one or "
        "more timesteps of 'dump custom' (ITEM: ATOMS, columns by name: id, x y z, vx vy vz, "
        "radius or diameter; type, omegax omegay omegaz optional) or of 'dump local' of pair "
        "contacts (ITEM: ENTRIES); docs/lammps_dumps.md.");
    add("Contact columns", lammps_dump.contact_columns,
        "The meaning of each column of a contact dump, in order (the column names of dump local "
        "say nothing): id1, id2 (the pair), fx, fy, fz (the force on id1 from id2, as LIGGGHTS' "
        "compute pair/gran/local gives it), optionally cx, cy, cz (the contact point, else the "
        "point between the surfaces on the line of centres); any other word skips a column. The "
        "default is the output of 'compute ID all pair/gran/local id force'.");
    add("Time step", lammps_dump.time_step, "s", lammps_dump.time_step_range,
        "Simulated time of one dump step (the dump's timestep counts steps); required to read "
        "dumps (0: not given).");
    add("Rotation start step", lammps_dump.rotation_start_step,
        lammps_dump.rotation_start_step_range,
        "The timestep at which the drum began to turn: a dump at step s is at N_r = (s - start) "
        "dt / period rotations.");
    add("Drum diameter", lammps_dump.drum_diameter, "m", lammps_dump.drum_size_range,
        "Inner diameter of the dumped run's drum; required to read dumps (0: not given).");
    add("Drum length", lammps_dump.drum_length, "m", lammps_dump.drum_size_range,
        "Axial length between the end walls of the dumped run's drum; required to read dumps "
        "(0: not given).");
    add("Angular velocity", lammps_dump.angular_velocity, "rad/s",
        lammps_dump.angular_velocity_range,
        "Omega of the dumped run's drum (its period 2 pi / Omega); required to read dumps (0: "
        "not given).");
    add("Axis", lammps_dump.axis, dump_axis_names,
        "The drum's axis in the dump's frame. y: as this project (gravity along -z); x: gravity "
        "along -z, the dump's (x, y, z) becomes (-y, x, z); z: gravity along -y, (x, y, z) "
        "becomes (x, -z, y). Positions, velocities, spins and forces are turned alike.");
    add("Drum centre", lammps_dump.drum_centre,
        "The middle of the drum's axis, between its end walls, in the dump's frame: three "
        "numbers x y z [m], subtracted from every position before the turn of Axis.");
    leave();
  }

  void CaseParameters::enter(const std::string &section)
  {
    handler.enter_subsection(section);
    current_section.push_back(section);
  }

  void CaseParameters::leave()
  {
    handler.leave_subsection();
    current_section.pop_back();
  }

  void CaseParameters::declare(const std::string &name, const std::string &default_value,
                               const dealii::Patterns::PatternBase &pattern, Entry entry,
                               const std::function<void(const std::string &)> &action)
  {
    std::string documentation = entry.description;
    if (!entry.unit.empty())
      documentation += " Unit: " + entry.unit + ".";
    if (!entry.allowed.empty())
      documentation += " Allowed: " + entry.allowed + ".";
    handler.declare_entry(name, default_value, pattern, documentation);
    handler.add_action(name, action);
    entry.section = current_section;
    entry.name = name;
    entry.default_value = default_value;
    entries.push_back(std::move(entry));
  }

  void CaseParameters::add(const std::string &name, double &value, const std::string &unit,
                           const base::Range &range, const std::string &description)
  {
    declare(
        name, format(value), dealii::Patterns::Double(range.lower, range.upper),
        Entry{{}, name, description, unit, range.to_string(), "", Kind::real},
        [&value](const std::string &text) { value = dealii::Utilities::string_to_double(text); });
  }

  void CaseParameters::add(const std::string &name, std::int64_t &value, const base::Range &range,
                           const std::string &description)
  {
    declare(name, std::to_string(value),
            dealii::Patterns::Integer(static_cast<int>(range.lower), static_cast<int>(range.upper)),
            Entry{{}, name, description, "", range.to_string(), "", Kind::integer},
            [&value](const std::string &text) { value = std::stoll(text); });
  }

  void CaseParameters::add(const std::string &name, bool &value, const std::string &description)
  {
    declare(name, value ? "true" : "false", dealii::Patterns::Bool(),
            Entry{{}, name, description, "", "true|false", "", Kind::boolean},
            [&value](const std::string &text) { value = text == "true" || text == "yes"; });
  }

  void CaseParameters::add(const std::string &name, std::string &value,
                           const std::string &description)
  {
    declare(name, value, dealii::Patterns::Anything(),
            Entry{{}, name, description, "", "", "", Kind::text},
            [&value](const std::string &text) { value = text; });
  }

  void CaseParameters::add(const std::string &name, std::vector<double> &values,
                           const std::string &unit, const std::string &description)
  {
    declare(name, "", dealii::Patterns::List(dealii::Patterns::Double()),
            Entry{{}, name, description, unit, "a comma-separated list of numbers", "", Kind::text},
            [&values](const std::string &text) {
              values =
                  dealii::Utilities::string_to_double(dealii::Utilities::split_string_list(text));
            });
  }

  template <typename Enum, std::size_t n>
  void CaseParameters::add(const std::string &name, Enum &value,
                           const base::EnumNames<Enum, n> &names, const std::string &description)
  {
    const std::string key = join(current_section, "/") + "/" + name;
    declare(name, base::to_string(names, value),
            dealii::Patterns::Selection(base::selection_pattern(names)),
            Entry{{}, name, description, "", base::selection_pattern(names), "", Kind::text},
            [&value, &names, key](const std::string &text) {
              value = base::parse_enum(names, text, key);
            });
  }

  void CaseParameters::parse(std::istream &input, const std::string &source)
  {
    try
      {
        handler.parse_input(input, source);
      }
    catch (const dealii::ExceptionBase &error)
      {
        std::ostringstream info;
        error.print_info(info);
        std::string message = collapse_whitespace(info.str());
        // An override has no lines of its own: name the option, not a line of it.
        if (source.rfind("--set", 0) == 0)
          message =
              std::regex_replace(message, std::regex("^Line <\\d+> of file <(.*?)>?: "), "$1: ");
        throw base::InputError(message);
      }
  }

  std::size_t CaseParameters::parse_file(const std::filesystem::path &file)
  {
    std::ifstream input(file);
    if (!input)
      throw base::InputError("cannot read parameter file " + file.string());
    std::ostringstream text;
    text << input.rdbuf();
    const std::size_t n_set = refuse_repeated_keys(text.str(), file.string());
    std::istringstream parsed(text.str());
    parse(parsed, file.string());
    return n_set;
  }

  void CaseParameters::parse_override(const std::string &assignment)
  {
    const auto equals = assignment.find('=');
    if (equals == std::string::npos || equals == 0)
      throw base::InputError("--set \"" + assignment +
                             "\": expected \"Section/Subsection/Name=value\"");
    std::vector<std::string> path =
        dealii::Utilities::split_string_list(assignment.substr(0, equals), '/');
    const std::string name = path.back();
    path.pop_back();

    // An override is a one-entry parameter file, so that it is checked and
    // reported exactly like a line of the case file.
    std::string text;
    for (const auto &section : path)
      text += "subsection " + section + "\n";
    text += "set " + name + " = " + assignment.substr(equals + 1) + "\n";
    for (std::size_t i = 0; i < path.size(); ++i)
      text += "end\n";
    std::istringstream input(text);
    parse(input, "--set \"" + assignment + "\"");
  }

  void CaseParameters::validate() const
  {
    sample.validate();
    drum.validate();
    simulation.validate();
    simulation.contact.validate(static_cast<int>(sample.n_size_classes));
    output.validate();
    observables.validate();
    coarse_graining.validate();
    continuum.validate();
    lammps_dump.validate();
    // The bidisperse closure is a law of two classes; the solver would refuse
    // it later without naming what the user set.
    if (continuum.closure == continuum::SegregationClosure::bidisperse &&
        sample.n_size_classes != 2)
      throw base::InputError("Continuum/Closure = bidisperse needs two size classes, and "
                             "Sample/Number of size classes = " +
                             std::to_string(sample.n_size_classes) +
                             ": set Sample/Number of size classes = 2, or Continuum/Closure = "
                             "polydisperse or per class");
    const auto profile_values = static_cast<std::int64_t>(continuum.class_profile.size());
    if (continuum.closure == continuum::SegregationClosure::per_class &&
        continuum.coefficients == CoefficientSource::case_values &&
        profile_values != sample.n_size_classes)
      throw base::InputError(
          "Continuum/Class segregation profile: " + std::to_string(profile_values) +
          " values; the per-class closure with Model coefficients = case needs one per size "
          "class (Sample/Number of size classes = " +
          std::to_string(sample.n_size_classes) + ")");
  }

  void CaseParameters::print_prm(std::ostream &out) const
  {
    handler.print_parameters(out, dealii::ParameterHandler::ShortPRM |
                                      dealii::ParameterHandler::KeepDeclarationOrder);
    out << '\n';
  }

  std::string CaseParameters::value(const Entry &entry) const
  {
    for (const auto &section : entry.section)
      handler.enter_subsection(section);
    const std::string text = handler.get(entry.name);
    for (std::size_t i = 0; i < entry.section.size(); ++i)
      handler.leave_subsection();
    return text;
  }

  nlohmann::json CaseParameters::to_json() const
  {
    nlohmann::json result = nlohmann::json::object();
    for (const auto &entry : entries)
      {
        nlohmann::json *node = &result;
        for (const auto &section : entry.section)
          node = &(*node)[section];
        const std::string text = value(entry);
        switch (entry.kind)
          {
          case Kind::real:
            (*node)[entry.name] = dealii::Utilities::string_to_double(text);
            break;
          case Kind::integer:
            (*node)[entry.name] = std::stoll(text);
            break;
          case Kind::boolean:
            (*node)[entry.name] = text == "true" || text == "yes";
            break;
          case Kind::text:
            (*node)[entry.name] = text;
            break;
          }
      }
    return result;
  }

  void CaseParameters::print_markdown(std::ostream &out) const
  {
    out << "# Parameters of a case\n\n"
        << "Generated by `run_case --print-parameters`; do not edit by hand.\n"
        << "Set them in `CASE_DIR/case.prm`, in a preset `CASE_DIR/presets/NAME.prm`, or on the\n"
        << "command line with `--set \"Section/Name=value\"`. SI units throughout.\n"
        << "A file that sets one parameter twice is refused (exit status 2), naming both lines,\n"
        << "as is a `case.prm` that sets none; a preset or `--set` may set again what\n"
        << "`case.prm` sets.\n";
    std::vector<std::string> printed_section;
    for (const auto &entry : entries)
      {
        if (entry.section != printed_section)
          {
            out << "\n## " << join(entry.section, "/") << "\n\n"
                << "| Parameter | Default | Unit | Allowed | Meaning |\n"
                << "| --- | --- | --- | --- | --- |\n";
            printed_section = entry.section;
          }
        out << "| `" << entry.name << "` | `" << entry.default_value << "` | "
            << (entry.unit.empty() ? "-" : entry.unit) << " | "
            << (entry.allowed.empty() ? "any" : entry.allowed) << " | " << entry.description
            << " |\n";
      }
  }
} // namespace coupling
